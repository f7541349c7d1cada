#!/usr/bin/env bash
# Opens the Whirl workbench on its built-in default model (Friswell 5.9.1). Without a display it
# says so and writes the default views as PNG files to whirl-views/ instead.
# Extra arguments replace the default command, e.g. `scripts/run.sh check assets/models/jeffcott.toml`.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/ensure-rust.sh
source scripts/ensure-graphics.sh
exec cargo run --release --quiet -p whirl -- "$@"
