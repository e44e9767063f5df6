#!/usr/bin/env bash
# Makes `pio run -e native-offline -t exec` work without the PlatformIO
# registry: PlatformIO always wants the tool-scons package, so assemble it
# from the SCons wheel on PyPI into $PLATFORMIO_CORE_DIR.
# Needs: pip (PyPI reachable), python3. The platform is ./hostplat.
set -euo pipefail
: "${PLATFORMIO_CORE_DIR:?set PLATFORMIO_CORE_DIR (e.g. export PLATFORMIO_CORE_DIR=\$HOME/.platformio-offline)}"
scons_version=4.11.1
pkg_version=4.41101.0
dest="$PLATFORMIO_CORE_DIR/packages/tool-scons"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 -m pip download --quiet --no-deps "scons==$scons_version" -d "$tmp"
rm -rf "$dest"
mkdir -p "$dest"
python3 -m zipfile -e "$tmp"/scons-"$scons_version"-py3-none-any.whl "$dest"
cat > "$dest/scons.py" <<'PY'
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import SCons.Script  # noqa: E402

SCons.Script.main()
PY
printf '{"name":"tool-scons","version":"%s"}\n' "$pkg_version" > "$dest/package.json"
# Without .piopm PlatformIO ignores the folder and goes to the registry.
printf '{"type":"tool","name":"tool-scons","version":"%s","spec":{"owner":"platformio","id":null,"name":"tool-scons","requirements":null,"uri":null}}\n' \
  "$pkg_version" > "$dest/.piopm"
echo "tool-scons $pkg_version installed in $dest"
echo "now: export PLATFORMIO_SETTING_ENABLE_TELEMETRY=No PLATFORMIO_SETTING_CHECK_PLATFORMIO_INTERVAL=3650"
echo "     cd firmware && pio run -e native-offline -t exec"
