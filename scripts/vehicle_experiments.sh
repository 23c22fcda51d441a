#!/usr/bin/env bash
# Model-aided navigation on the simulator's two vehicles (issue 26), end to end with the CLI.
# For REMUS 100 and the LAUV (config/vehicles/lauv_6dof.yaml, which only the simulator reads):
#   1. identify the navigation model from the vehicle's own trial (REMUS: speed_steps with the
#      REMUS file as prior; LAUV: lauv_trials with the owner's prior config/vehicles/lauv.yaml);
#   2. fly the 95-min survey with the 30-min USBL outage (hugin_dropout, lauv_survey): model-
#      aided without DVL, and the DVL failing at the outage's start under `auto` and `both`;
#   3. evaluate: the outage's max error and horizontal NEES per dof, with the current before it.
# Usage: scripts/vehicle_experiments.sh [OUT_DIR] [FUSION_YAML] [SEED]   (default /tmp/vehicles;
# what is there is reused). FUSION_YAML is merged into both vehicles' configuration (e.g. a site
# file's fusion.colored); SEED simulates all four missions with that seed instead of each
# scenario's (another draw of every sensor's errors and noise, the trials included). Give a new
# OUT_DIR with either. About 35 min on 2 cores from nothing.
set -euo pipefail
out=${1:-/tmp/vehicles}
extra=${2:+$(realpath "$2")}
seed=${3:-}
here=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out/bags" "$out/runs"
cd "$out"
jobs=$(nproc)

simulate() {
    [ -e "bags/$1" ] || model-aided-nav simulate "$1" ${seed:+--seed "$seed"} --out "bags/$1"
}
for mission in speed_steps hugin_dropout lauv_trials lauv_survey; do simulate "$mission"; done
identify() {  # OUT TRIAL [PRIOR]
    [ -e "$1.yaml" ] || model-aided-nav identify "bags/$2" ${3:+--vehicle "$3"} \
        --out "$1.yaml" --report "$1.identify.json" > "$1.log"
}
identify remus speed_steps &
identify lauv lauv_trials "$here/config/vehicles/lauv.yaml"
wait
for vehicle in remus lauv; do
    printf 'interfaces:\n  vehicle: %s\n' "$PWD/$vehicle.yaml" > "nav_$vehicle.yaml"
    [ -z "$extra" ] || cat "$extra" >> "nav_$vehicle.yaml"
done

fail=dvl:3720:1e9  # the DVL fails when the fixes stop (62 min) and never comes back
runs=()
for pair in remus:hugin_dropout lauv:lauv_survey; do
    vehicle=${pair%%:*} bag=${pair#*:}
    runs+=("${vehicle}_model $bag model nav_$vehicle.yaml"
           "${vehicle}_auto $bag auto nav_$vehicle.yaml $fail"
           "${vehicle}_both $bag both nav_$vehicle.yaml $fail")
done
run_one() {
    set -- $1
    [ -e "runs/$1" ] && return
    model-aided-nav run "bags/$2" --config "$4" --aiding "$3" ${5:+--outage "$5"} \
        --out "runs/$1.partial" > "runs/$1.log" 2>&1
    mv "runs/$1.partial" "runs/$1"
}
export -f run_one
rm -rf runs/*.partial
printf '%s\n' "${runs[@]}" | xargs -P "$jobs" -I{} bash -c 'run_one "{}"'
for vehicle in remus lauv; do
    model-aided-nav evaluate "runs/${vehicle}_model" "runs/${vehicle}_auto" \
        "runs/${vehicle}_both" --json "$vehicle.json" | tee "$vehicle.txt"
done
