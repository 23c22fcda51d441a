#!/usr/bin/env bash
# The paper's experiments on the full simulated missions (issue 6), end to end with the CLI:
#   1. the headline: hugin_dropout (95 min, navigation-grade IMU, 30-min USBL outage), no DVL,
#      the vehicle model identified from speed_steps, model-aided vs traditional INS;
#   2. the DVL failing when the fixes stop on hugin_dropout: aiding switch `auto` vs `both`;
#   3. the same outage on mems_survey (MEMS IMU): model-aided vs traditional.
# Usage: scripts/paper_experiments.sh [OUT_DIR]   (default /tmp/paper_experiments; bags already
# there are reused: the simulator is deterministic). About 20 min on 2 cores.
set -euo pipefail
out=${1:-/tmp/paper_experiments}
mkdir -p "$out/bags"
cd "$out"
jobs=$(nproc)

for mission in hugin_dropout speed_steps mems_survey; do
    [ -e "bags/$mission" ] || model-aided-nav simulate "$mission" --out "bags/$mission"
done
[ -e identified.yaml ] || model-aided-nav identify bags/speed_steps --out identified.yaml \
    --report identify.json
printf 'interfaces:\n  vehicle: %s\n' "$PWD/identified.yaml" > nav.yaml
# The MEMS runs tell the filter what IMU it has (the simulator's preset, REFERENCE.md §3.1:
# 10 deg/h turn-on bias drifting 5 deg/h over 600 s, 0.4 deg/sqrt(h), 50 ug, 0.07 m/s/sqrt(h)).
cat nav.yaml - > nav_mems.yaml <<'YAML'
fusion:
  imu:
    gyro_arw_deg_rt_h: 0.4
    accel_vrw_m_s_rt_h: 0.07
    gyro_bias_deg_h: 10.0
    gyro_bias_tau_s: 600.0
    accel_bias_ug: 50.0
    accel_bias_tau_s: 600.0
YAML

# The DVL fails at the USBL outage's start (62 min) and never comes back.
fail=dvl:3720:1e9
runs=(
    "hugin_dropout model nav.yaml"
    "hugin_dropout none nav.yaml"
    "hugin_dropout auto nav.yaml $fail"
    "hugin_dropout both nav.yaml $fail"
    "mems_survey model nav_mems.yaml"
    "mems_survey none nav_mems.yaml"
)
run_one() {
    set -- $1
    local dest="runs/$1_$2"
    [ -e "$dest" ] && return
    model-aided-nav run "bags/$1" --config "$3" --aiding "$2" \
        ${4:+--outage "$4"} --out "$dest.partial" > "$dest.log" 2>&1
    mv "$dest.partial" "$dest"
}
export -f run_one
mkdir -p runs
rm -rf runs/*.partial
printf '%s\n' "${runs[@]}" | xargs -P "$jobs" -I{} bash -c 'run_one "{}"'

model-aided-nav evaluate runs/hugin_dropout_model runs/hugin_dropout_none \
    --json headline.json --plots plots/headline
model-aided-nav evaluate runs/hugin_dropout_auto runs/hugin_dropout_both \
    --json dvl_fails.json --plots plots/dvl_fails
model-aided-nav evaluate runs/mems_survey_model runs/mems_survey_none \
    --json mems.json --plots plots/mems
