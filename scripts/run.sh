#!/usr/bin/env bash
# Runs Whirl on its built-in default model (Friswell 5.9.1): complex modes at 4000 rpm.
# Extra arguments replace the default command, e.g. `scripts/run.sh check assets/models/jeffcott.toml`.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/ensure-rust.sh
if [ "$#" -eq 0 ]; then
    set -- modes --speed 4000rpm
fi
exec cargo run --release --quiet -p whirl -- "$@"
