"""Build the installable Blender extension zip from edgeflux_blender/.

    python3 plugins/blender/build_extension.py [OUT_DIR]

Writes OUT_DIR/edgeflux-VERSION.zip (default OUT_DIR: target/) with
blender_manifest.toml at its root, as Blender 4.2+ expects. Install it in
Blender with Edit > Preferences > Get Extensions > Install from Disk, or
`blender --command extension install-file -r user_default FILE`.
"""
import os
import sys
import tomllib
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE = os.path.join(HERE, "edgeflux_blender")


def build(out_dir):
    with open(os.path.join(PACKAGE, "blender_manifest.toml"), "rb") as f:
        manifest = tomllib.load(f)
    for key in ("schema_version", "id", "version", "name", "tagline", "maintainer", "type", "blender_version_min", "license"):
        if key not in manifest:
            raise SystemExit(f"blender_manifest.toml: missing '{key}'")
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, f"{manifest['id']}-{manifest['version']}.zip")
    tmp = path + ".tmp"
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for name in sorted(os.listdir(PACKAGE)):
            if name.endswith((".py", ".toml")):
                z.write(os.path.join(PACKAGE, name), name)
    os.replace(tmp, path)
    return path


if __name__ == "__main__":
    root = os.path.dirname(os.path.dirname(HERE))
    print(build(sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "target")))
