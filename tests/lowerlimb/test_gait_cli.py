"""``arthrolab gait loads`` end to end (subprocess, JSON on stdout)."""
import json
import subprocess
import sys
from pathlib import Path


def test_gait_loads_cli_json(tmp_path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "arthrolab", "gait", "loads", "--case", "III", "--json",
           "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                          cwd=str(Path(__file__).resolve().parents[2]))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["case"] == "III" and doc["solver"] == "osqp"
    assert len(doc["force_N"]) == len(doc["time_s"])
    assert doc["max_moment_residual_Nm"] < 1e-6
    assert "frames" in proc.stderr
    for f in doc["files"]:
        assert Path(f).exists()
    assert (out / "loads_caseIII.sto").read_text().splitlines()[5] == "endheader"
