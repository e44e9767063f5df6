#!/usr/bin/env python3
"""What the glue's host tests need from a real ESP-IDF configure: the
sdkconfig.h that kconfgen generated and the include directories and
definitions ESP-IDF gives the glue component (sg_esp32).

    idf_host_flags.py WORK_DIR IMAGE OUT_DIR

Reads WORK_DIR/build-IMAGE/{config/sdkconfig.h,compile_commands.json} (a kept
work directory of the ESP-IDF check) and writes OUT_DIR/config/sdkconfig.h
and OUT_DIR/idf_host_flags.cmake. Include directories inside WORK_DIR (the
project's own, and the work copy's config dir) are left out: the host build
adds the repository's own include dirs and OUT_DIR/config itself.
"""
from __future__ import annotations

import json
import shlex
import shutil
import sys
from pathlib import Path


def cmake_list(values: list[str]) -> str:
    return "\n".join(f'  "{v}"' for v in values)


def main() -> int:
    if len(sys.argv) != 4:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    work, image, out = Path(sys.argv[1]).resolve(), sys.argv[2], Path(sys.argv[3])
    build = work / f"build-{image}"
    glue_src = (work / "firmware" / "esp32" / "src").resolve()
    entry = None
    for e in json.loads((build / "compile_commands.json").read_text()):
        if glue_src in Path(e["file"]).resolve().parents:
            entry = e
            break
    if entry is None:
        print(f"idf_host_flags: no glue source (firmware/esp32/src) in {build}/compile_commands.json",
              file=sys.stderr)
        return 1
    args = shlex.split(entry["command"])
    includes, defines = [], []
    for i, a in enumerate(args):
        if a in ("-I", "-isystem") and i + 1 < len(args):
            a = "-I" + args[i + 1]
        if a.startswith("-I"):
            d = Path(a[2:]).resolve()
            if d != work and work not in d.parents:
                includes.append(str(d))
        elif a.startswith("-D"):
            defines.append(a[2:])
    (out / "config").mkdir(parents=True, exist_ok=True)
    shutil.copyfile(build / "config" / "sdkconfig.h", out / "config" / "sdkconfig.h")
    desc = json.loads((build / "project_description.json").read_text())
    (out / "idf_host_flags.cmake").write_text(
        "# Written by tools/idf_host_flags.py from a real ESP-IDF configure; do not edit.\n"
        f'set(SG_IDF_TARGET "{desc.get("target", "")}")\n'
        f'set(SG_IDF_VERSION "{desc.get("git_revision", "")}")\n'
        f"set(SG_IDF_INCLUDE_DIRS\n{cmake_list(includes)})\n"
        f"set(SG_IDF_DEFINES\n{cmake_list([d.replace(chr(34), chr(92) + chr(34)) for d in defines])})\n")
    print(f"idf_host_flags: {len(includes)} include dirs, {len(defines)} definitions -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
