"""The import layers of animlib hold (.importlinter, checked with import-linter's lint-imports)."""

import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_import_layers_are_kept():
    """lint-imports keeps every contract: tools > viz > chapters > simulation > private helpers, no plotting in the maths."""
    lint = pathlib.Path(sys.executable).with_name("lint-imports")
    result = subprocess.run([str(lint), "--config", str(ROOT / ".importlinter"), "--no-cache"],
                            cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    assert "0 broken" in result.stdout


def test_the_layer_check_can_fail(tmp_path):
    """A contract that forbids numpy in animlib.rotations is reported broken (the check is live)."""
    config = tmp_path / "broken.ini"
    config.write_text("[importlinter]\nroot_package = animlib\ninclude_external_packages = True\n\n"
                      "[importlinter:contract:numpy]\nname = no numpy\ntype = forbidden\n"
                      "source_modules =\n    animlib.rotations\nforbidden_modules =\n    numpy\n")
    lint = pathlib.Path(sys.executable).with_name("lint-imports")
    result = subprocess.run([str(lint), "--config", str(config), "--no-cache"], cwd=ROOT,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode != 0 and "BROKEN" in result.stdout
