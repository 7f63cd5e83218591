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


def test_gait_loads_all_cases_end_to_end(tmp_path, capsys):
    """`arthrolab gait loads --case all --json`: one document with the six cases; every frame
    either converged or infeasible (reported), and the side-by-side figure written."""
    import json

    from arthrolab.cli import main

    code = main(["gait", "loads", "--case", "all", "--out", str(tmp_path), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code in (0, 1)
    assert sorted(doc["summary"]) == ["I", "II", "III", "IV", "V", "VI"]
    for case, s in doc["summary"].items():
        assert s["failed"] == 0, case                       # no frame ends unsolved and unexplained
        assert s["converged"] + s["infeasible"] == s["frames"], case
    assert doc["summary"]["III"]["converged"] == doc["summary"]["III"]["frames"]
    assert list(tmp_path.glob("*.png")), "no figure written"
