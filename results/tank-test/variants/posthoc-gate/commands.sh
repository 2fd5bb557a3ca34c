#!/usr/bin/env bash
# Where does the residual's attitude miss on the twin come from? Trained actors flown again with
# a gate written into their policy.json after training (nothing is retrained), beside the same
# actors as trained. Gate scales are on [z_err, phi_err, theta_err, w, p, q] (algo.residual_gate).
#   narrow/: the ungated variant scale0.1-explore0.05's last actors with the gate
#            [0.1, 0.05, 0.05, 0.2, 0.2, 0.2] (is the miss an offset left at the set-point?)
#   wide/:   the gated variant gate-scale0.1-explore0.05's best and last actors with a gate three
#            times wider, [0.3, 0.15, 0.15, 0.6, 0.6, 0.6] (is the rest the correction acting at
#            the sensor-noise level in the hold?)
# Usage, from the repository root: bash results/tank-test/variants/posthoc-gate/commands.sh
set -euo pipefail
HERE=results/tank-test/variants/posthoc-gate
V=results/tank-test/variants
regate() {  # regate SRC_DIR DST_DIR GATE_JSON
  mkdir -p "$2"
  cp "$1/actor.onnx" "$2/"
  python - "$1/policy.json" "$2/policy.json" "$3" <<'PY'
import json, sys
policy = json.load(open(sys.argv[1]))
policy["residual"]["gate"] = json.loads(sys.argv[3])
policy["residual"]["mapping"] = ("action = clip(base_action + scale * g * thrust_n / thrust_limit_n, -1, 1), "
                                 "g = min(1, norm(obs_i / gate_i over gate_i > 0))")
json.dump(policy, open(sys.argv[2], "w"), indent=2)
PY
}
for s in 0 1 2 3 4; do
  regate "$V/scale0.1-explore0.05/actors/seed-$s/last" "$HERE/narrow/actors/seed-$s" "[0.1, 0.05, 0.05, 0.2, 0.2, 0.2]"
  regate "$V/gate-scale0.1-explore0.05/actors/seed-$s" "$HERE/wide/actors/seed-$s" "[0.3, 0.15, 0.15, 0.6, 0.6, 0.6]"
  regate "$V/gate-scale0.1-explore0.05/actors/seed-$s/last" "$HERE/wide/actors/seed-$s/last" "[0.3, 0.15, 0.15, 0.6, 0.6, 0.6]"
done
uuvrl tank-test --out "$HERE/narrow" \
    $(for s in 0 1 2 3 4; do echo "--controller gated-after-training=$HERE/narrow/actors/seed-$s"; done) \
    $(for s in 0 1 2 3 4; do echo "--controller as-trained=$V/scale0.1-explore0.05/actors/seed-$s/last"; done)
uuvrl tank-test --out "$HERE/wide" \
    $(for s in 0 1 2 3 4; do echo "--controller wider-gate-best=$HERE/wide/actors/seed-$s"; done) \
    $(for s in 0 1 2 3 4; do echo "--controller wider-gate-last=$HERE/wide/actors/seed-$s/last"; done)
