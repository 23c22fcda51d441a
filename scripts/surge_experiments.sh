#!/usr/bin/env bash
# The surge networks' experiments (issue 7) on the full simulated missions, with the CLI:
#   1. train MLP, LSTM, CNN, C-LSTM on speed_steps; score them with the propeller and kinetic
#      models on held-out missions: hugin_dropout, speed_steps with another seed (same legs,
#      other noise) and alr_dvl_denied (a vehicle trimmed 5 N heavier, flying at 1 m/s);
#   2. the same for the alr_dvl_denied trim: trained on speed_steps_alr (speed_steps flown by
#      that trim), scored on alr_dvl_denied;
#   3. alr_dvl_denied navigated through its 23-min DVL outage (deep water, minutes 29-53) with
#      the network, the kinetic model, neither, and the paper's plain dead reckoning (eq. 5).
# Usage: scripts/surge_experiments.sh [OUT_DIR]   (default /tmp/surge; what is already there is
# reused: simulation and training are deterministic). About 40 min on 2 cores from nothing.
set -euo pipefail
out=${1:-/tmp/surge}
mkdir -p "$out/bags" "$out/runs"
cd "$out"
jobs=$(nproc)
archs=(mlp lstm cnn clstm)

simulate() {  # NAME SCENARIO [ARGS]
    local name=$1; shift
    [ -e "bags/$name" ] || model-aided-nav simulate "$@" --out "bags/$name"
}
simulate speed_steps speed_steps
simulate speed_steps_s11 speed_steps --seed 11
simulate hugin_dropout hugin_dropout
simulate alr_dvl_denied alr_dvl_denied
simulate speed_steps_alr speed_steps_alr

for trim in "" _alr; do
    [ -e "identified$trim.yaml" ] || model-aided-nav identify "bags/speed_steps$trim" \
        --out "identified$trim.yaml" --report "identify$trim.json" > "identify$trim.log"
    for arch in "${archs[@]}"; do
        [ -e "${arch}$trim.npz" ] || model-aided-nav train-surge "bags/speed_steps$trim" \
            --arch "$arch" --vehicle "identified$trim.yaml" --out "${arch}$trim.npz" \
            > "train_${arch}$trim.log"
    done
done

models() { for arch in "${archs[@]}"; do printf -- '--model %s%s.npz ' "$arch" "$1"; done; }
# 1. and 2.: the DL paper's Tables 2-3 (the propeller model's k_p and the kinetic model are
# identify's, from the same training mission).
model-aided-nav eval-surge bags/speed_steps_s11 bags/hugin_dropout bags/alr_dvl_denied \
    $(models "") --vehicle identified.yaml --json surge_default_trim.json \
    --plots plots/default_trim | tee surge_default_trim.txt
# The DVL has no bottom lock over the deep water from 1762 s to 3154 s.
model-aided-nav eval-surge bags/alr_dvl_denied $(models _alr) --vehicle identified_alr.yaml \
    --dead-reckon 1762:3154 --json surge_alr_trim.json --plots plots/alr_trim \
    | tee surge_alr_trim.txt

# 3.: navigation on alr_dvl_denied with the alr trim's vehicle file and CNN.
printf 'interfaces:\n  vehicle: %s\nsurge_estimator:\n  model: %s\n' \
    "$PWD/identified_alr.yaml" "$PWD/cnn_alr.npz" > nav_alr.yaml
cat nav_alr.yaml - > nav_alr_dl.yaml <<'YAML'
switch:
  model_source: dl
YAML
runs=(
    "alr_auto_dl auto nav_alr_dl.yaml"
    "alr_auto_kinetic auto nav_alr.yaml"
    "alr_dvl dvl nav_alr.yaml"
    "alr_dl dl nav_alr.yaml"
    "alr_model model nav_alr.yaml"
    "alr_none none nav_alr.yaml"
)
run_one() {
    set -- $1
    [ -e "runs/$1" ] && return
    model-aided-nav run bags/alr_dvl_denied --config "$3" --aiding "$2" \
        --out "runs/$1.partial" > "runs/$1.log" 2>&1
    mv "runs/$1.partial" "runs/$1"
}
export -f run_one
rm -rf runs/*.partial
printf '%s\n' "${runs[@]}" | xargs -P "$jobs" -I{} bash -c 'run_one "{}"'
model-aided-nav evaluate runs/alr_auto_dl runs/alr_auto_kinetic runs/alr_dvl \
    --window dvl_outage:1762:3154 --json alr_auto.json --plots plots/alr_auto
model-aided-nav evaluate runs/alr_dl runs/alr_model runs/alr_none \
    --window dvl_outage:1762:3154 --json alr_no_dvl.json --plots plots/alr_no_dvl
