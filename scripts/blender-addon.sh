#!/usr/bin/env bash
# Makes the Blender add-on zip (blender/mamm_blender -> mamm_blender/... in the zip), the file
# Edit > Preferences > Add-ons > Install takes. Usage: bash scripts/blender-addon.sh [OUT.zip]
# (default build/mamm_blender.zip). Written through a temporary file and a rename.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src="$here/../blender/mamm_blender"
out=${1:-$here/../build/mamm_blender.zip}
mkdir -p "$(dirname "$out")"
python3 - "$src" "$out" <<'PY'
import os, sys, zipfile
src, out = sys.argv[1], sys.argv[2]
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for name in sorted(os.listdir(src)):
        if name.endswith(".py"):
            z.write(os.path.join(src, name), "mamm_blender/" + name)
os.replace(tmp, out)
print(out)
PY
