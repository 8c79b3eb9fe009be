#!/usr/bin/env bash
# Record the CI bags of tests/data again: one bag directory per scenario in tests/data/scenarios,
# the simulator, controller and scenario player in lockstep, recorded by omnibase_bag's recorder
# (omnibase_bringup.regenerate: the orchestration of the demo, one process per node).
#   tests/data/regenerate.sh            (after changing the simulator, the controller or a scenario)
set -euo pipefail
DATA=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
"$DATA/../../omnibase.sh" setup
set +u
# shellcheck disable=SC1091
. "$DATA/../../env.sh"
set -u
exec python -m omnibase_bringup.regenerate "$DATA"/scenarios/*.yaml -o "$DATA"
