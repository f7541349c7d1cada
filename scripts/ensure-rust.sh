# Sourced by run.sh and test.sh: makes sure a Rust toolchain (≥ 1.85, edition 2024) is on PATH.
# Where none is installed (a fresh Debian 12), Debian's own current toolchain is installed.
if ! command -v cargo >/dev/null 2>&1; then
    for d in "$HOME/.cargo/bin" /usr/local/cargo/bin; do
        [ -x "$d/cargo" ] && export PATH="$d:$PATH" && break
    done
fi
if ! command -v cargo >/dev/null 2>&1; then
    echo "whirl: no Rust toolchain found; installing Debian's rustc-web and cargo-web" >&2
    apt-get update
    apt-get install -y --no-install-recommends rustc-web cargo-web gcc libc6-dev ca-certificates
fi
