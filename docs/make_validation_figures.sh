#!/usr/bin/env bash
# Remake every figure of docs/validation.md from the shipped data (and the
# delta 4 jamming points from its results).  Each line is also quoted under
# its figure in docs/validation.md.
set -euo pipefail
cd "$(dirname "$0")/.."
V=docs/data/validation
V2=docs/data/validation_delta2
F=docs/figures/validation
mkdir -p "$F"
susp fit $V/results.nc --output $V/jamming.nc
susp fit $V2/results.nc --output $V2/jamming.nc
susp plot $V/results.nc --kind flow-curve --phi 0.55 -o $F/flow_curves_phi055.png
susp plot $V/results.nc --kind flow-curve --alpha 0.4 --per phi -o $F/flow_curves_alpha04.png
susp plot $V/results.nc --kind eta-alpha --phi 0.55 --per stress -o $F/eta_alpha_phi055.png
susp plot $V/results.nc --kind eta-alpha --stress 100 --per phi -o $F/eta_alpha_stress100.png
susp plot $V/results.nc --kind contacts --phi 0.55 --stress 100 -o $F/contacts_phi055_stress100.png
susp plot $V/jamming.nc --kind jamming --results $V/results.nc -o $F/jamming_delta4.png
susp plot $V2/jamming.nc --kind jamming --results $V2/results.nc -o $F/jamming_delta2.png
susp plot $V2/results.nc --kind flow-curve --alpha 0.25 --per phi -o $F/flow_curves_delta2_alpha025.png
susp predict fines --delta 4 --phi-init 0.50 --phi-init 0.55 --stress inf --packing fitted \
    --jamming $V/jamming.nc --plot $F/predict_fines_fitted.png
susp predict fines --delta 4 --phi-init 0.50 --phi-init 0.55 --stress inf --plot $F/predict_fines_ys.png
# claim 5 at N = 1000 (issue 10's campaign): eta_r against alpha on both frictional branches
susp plot docs/data/claim5/results.nc --kind eta-alpha --phi 0.58 --per stress -o $F/claim5_phi058.png
susp plot docs/data/claim5/results.nc --kind eta-alpha --phi 0.60 --per stress -o $F/claim5_phi060.png
# Fig. 2 and 2c at N = 1000 (issue 10's campaign), once its job files are in
G=docs/data/fig2_jamming
if [ -f $G/results.nc ]; then
    susp fit $G/results.nc --output $G/jamming.nc
    susp plot $G/jamming.nc --kind jamming --results $G/results.nc -o $F/fig2ab_n1000.png
fi
C=docs/data/fig2c
if [ -f $C/results.nc ]; then
    susp plot $C/results.nc --kind flow-curve --alpha 0.5 --phi 0.57 --per delta -o $F/fig2c_n1000.png
fi
