"""The example scripts run and write their figures (a coarse, short calc 2 here)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(script, *args):
    p = subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_envelope_and_calibration(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "fig3.png"
    text = run("envelope_and_calibration.py", out)
    assert out.stat().st_size > 20000
    assert "uniaxial_compression 456.65" in text and "fitted tau_nf 534" in text


def test_calc2_field(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "calc2.png"
    text = run("calc2_field.py", "--cell", 5000, "--days", 0.5, out)
    assert out.stat().st_size > 20000 and "200 points" in text
