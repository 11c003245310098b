#!/usr/bin/env bash
# build.sh: build dist/pickball-<version>.zip with Blender's own extension tool, checking the
# manifest's tags against Blender's list, and check what went into the zip.  Prints the zip's path.
# The tool: blender_ext.py from venv-5.3's bpy, else venv-4.2's (run by scripts/setup.sh), else
# $BLENDER's own (`blender --command extension build`, which validates tags the same way).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/env.sh"
repo=$(cd "$here/.." && pwd)
cd "$repo"

die() { printf 'build: %s\n' "$*" >&2; exit 1; }

ext_cmd=() py=python3
for venv in venv-5.3 venv-4.2; do
    for ext in "$PICKBALL_CACHE/$venv"/lib/python3*/site-packages/bpy/*/scripts/addons_core/bl_pkg/cli/blender_ext.py; do
        [ -f "$ext" ] || continue
        py="$PICKBALL_CACHE/$venv/bin/python"
        # The list Blender itself validates with (bl_extension_cli.py passes it as --valid-tags).
        tags="${ext%/addons_core/*}/modules/_bpy_internal/extensions/tags.py"
        [ -f "$tags" ] || die "no tags list at $tags"
        ext_cmd=("$py" "$ext") valid_tags=(--valid-tags "$tags")
        break 2
    done
done
if [ ${#ext_cmd[@]} -eq 0 ]; then
    [ -n "${BLENDER:-}" ] || die "no bpy in $PICKBALL_CACHE and no BLENDER: run scripts/setup.sh"
    ext_cmd=("$BLENDER" --factory-startup --command extension) valid_tags=()
fi

version=$("$py" -c 'import sys, tomllib; print(tomllib.load(open(sys.argv[1], "rb"))["version"])' \
          blender_manifest.toml) || die "cannot read the version from blender_manifest.toml"
zip="$repo/dist/pickball-$version.zip"
mkdir -p dist
rm -f "$zip"

run() { local out; out=$("$@" 2>&1) || { printf '%s\n' "$out" >&2; die "failed: $*"; }; }
run "${ext_cmd[@]}" build --source-dir "$repo" --output-filepath "$zip" "${valid_tags[@]}"
run "${ext_cmd[@]}" validate "$zip" "${valid_tags[@]}"

# What users get: the package and nothing of the development tree (the manifest's [build] section).
"$py" - "$zip" <<'EOF' || { rm -f "$zip"; die "wrong contents in $zip (see [build] in blender_manifest.toml)"; }
import sys, zipfile
names = zipfile.ZipFile(sys.argv[1]).namelist()
missing = [p for p in ("__init__.py", "blender_manifest.toml", "addon/", "operators/", "operators/icons/pickball.tool.dat")
           if not any(n == p or (p.endswith("/") and n.startswith(p)) for n in names)]
unwanted = [n for n in names if n.split("/")[0] in ("tests", "scripts", "docs", "dist", "README.md", "CHANGELOG.md", "ruff.toml")
            or any(part.startswith(".") or part == "__pycache__" for part in n.split("/"))
            or n.endswith((".pyc", ".zip"))]
for what, paths in (("missing", missing), ("should not be there", unwanted)):
    if paths:
        print(f"build: {what}: {', '.join(paths)}", file=sys.stderr)
sys.exit(1 if missing or unwanted else 0)
EOF
echo "$zip"
