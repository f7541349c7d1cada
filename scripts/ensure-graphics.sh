# Sourced by run.sh and test.sh: makes sure a Vulkan driver is installed for the off-screen
# renderer. Without a GPU that is Mesa's software rasteriser, lavapipe (mesa-vulkan-drivers).
if ! ls /usr/share/vulkan/icd.d/*.json >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "whirl: no Vulkan driver found; installing Mesa's (mesa-vulkan-drivers)" >&2
        apt-get update
        apt-get install -y --no-install-recommends mesa-vulkan-drivers
    else
        echo "whirl: no Vulkan driver found; install mesa-vulkan-drivers (or a GPU driver)" >&2
    fi
fi
# The Vulkan loader looks for a Wayland socket under XDG_RUNTIME_DIR; give it a private one.
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
    export XDG_RUNTIME_DIR="${TMPDIR:-/tmp}/whirl-runtime-$(id -u)"
    mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
fi
