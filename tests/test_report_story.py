"""The report tells a story: summary and verdicts first, named tables, overlays of several runs,
full provenance, a bounded size, and a layout that fits a laptop screen (headless Chromium).

Built from two real 1 s ``damperlab simulate`` runs (one with a softer topmount) and output
folders of the other commands in their current JSON formats, with full-size matplotlib
figures so that the size bound is tested on figures like the demo's.
"""

import html
import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

import damperlab as dl
from damperlab.cli import main
from damperlab.report import build_report
from damperlab.tracking import tracking_response

CHROMIUM = Path("/usr/bin/chromium")
SIZE_LIMIT = 1_000_000  # [bytes] the report of a demo-sized set of outputs
LAPTOP_WIDTH = 1280  # [px]
C_TM, CD, LEAK = "damper.topmount.damping", "rig.servo_valve.discharge_coefficient", "rig.actuator.leakage_area"


def _write(path: Path, data) -> None:
    path.write_text(json.dumps(data, indent=1))


_RENDERED: dict = {}


def _busy_figure(path: Path, seed: int, size=(12.6, 9.5), dpi=150) -> None:
    """A figure the size of the demo's biggest (4 panels of spectra, 1890 × 1425 px).

    Rendered once per ``seed % 3`` and size, then copied: three distinct images are enough
    for the compression, and rendering is the slow part of the fixture."""
    key = (seed % 3, size, dpi)
    if key in _RENDERED:
        path.write_bytes(_RENDERED[key])
        return
    from matplotlib.figure import Figure

    rng = np.random.default_rng(seed)
    fig = Figure(figsize=size, layout="constrained")
    for ax in fig.subplots(2, 2).ravel():
        for k in range(3):
            ax.semilogy(np.linspace(0, 500, 257), np.exp(rng.normal(size=257).cumsum() / 8) * (k + 1), lw=0.8)
        ax.set_title("band 50-500 Hz")
        ax.grid(True, which="both", alpha=0.3)
    fig.savefig(path, dpi=dpi)
    _RENDERED[key] = path.read_bytes()


def _calibration(folder: Path) -> None:
    folder.mkdir()
    free = [C_TM, CD, LEAK]
    unc = {C_TM: {"estimate": 20.1, "lower": 19.6, "upper": 20.6, "identifiable": True, "start": 44.75,
                  "unit": "N s/m", "truth": 20.0, "truth_inside_interval": True},
           CD: {"estimate": 0.4498, "lower": 0.4494, "upper": 0.4503, "identifiable": True, "start": 0.5527,
                "unit": "1", "truth": 0.45, "truth_inside_interval": True},
           LEAK: {"estimate": 1.8e-13, "lower": 0.0, "upper": None, "identifiable": False, "start": 9.7e-10,
                  "unit": "m^2", "truth": 1e-11, "truth_inside_interval": True,
                  "notes": ["insensitive across its whole range"]}}
    _write(folder / "calibration.json", {
        "problem": {"measurement": "synthetic.nc", "free": [{"path": p, "unit": unc[p]["unit"]} for p in free]},
        "method": "lm", "synthetic": True, "values": {p: unc[p]["estimate"] for p in free},
        "uncertainty": {"level": 0.95, "parameters": unc,
                        "correlation": [[1.0, 0.27, 0.33], [0.27, 1.0, -0.93], [0.33, -0.93, 1.0]]},
        "fit": {"cost_start": 7.07, "cost": 1.6e-4, "pearson_start": 0.998, "pearson": 0.9999994},
        "lack_of_fit": {"verdict": "model discrepancy", "trustworthy": False,
                        "message": "residual 3.1 times the noise level (p < 0.01)"},
        "methods": [{"method": "lm", "iterations": 7, "evaluations": 40, "cost": 1.6e-4, "status": "ftol"},
                    {"method": "nm", "iterations": 15, "evaluations": 60, "cost": 0.053, "status": "max iterations"}]})
    dl.save_parameters(dl.replace(dl.default_parameters(), {C_TM: 20.1}, source="calibration"),
                       folder / "calibrated.toml")
    for i, name in enumerate(("calibration_psd", "calibration_time", "calibration_trajectories")):
        _busy_figure(folder / f"{name}.png", i)


def _sensitivity(folder: Path) -> None:
    folder.mkdir()
    contributors = [{"factor": "topmount_stiffness", "label": "Topmount stiffness", "weight": -0.71},
                    {"factor": "bore_diameter", "label": "Pressure-tube diameter", "weight": 0.2}]
    _write(folder / "sensitivity.json", {"study": "table4", "method": "oat", "runs": 33, "failed": 2, "ranges": [
        {"range": "high", "min": 0.7, "max": 1.3,
         "bands": [{"band": "50-500 Hz", "low": 50.0, "high": 500.0, "contributors": contributors}]}]})
    for i, name in enumerate(("oat_pareto_low", "oat_pareto_high", "oat_tornado_low", "oat_tornado_high",
                              "oat_psd_low", "oat_psd_high", "oat_map_low", "oat_map_high")):
        _busy_figure(folder / f"{name}.png", 10 + i)


def _optimisation(folder: Path) -> None:
    folder.mkdir()
    _write(folder / "optimize.json", {
        "sign_convention": "change of band rms re the nominal design [dB]; negative = less vibration",
        "bands_Hz": [[50.0, 500.0]], "change_dB": [-2.57], "objective_dB": -2.57,
        "band_rms_nominal_m_s2": [1.23], "band_rms_optimised_m_s2": [0.916],
        "factors": {"damper.topmount.stiffness": {"nominal": 1.9e5, "optimised": 1.37e5, "bounds": [1.33e5, 2.47e5],
                                                  "unit": "N/m"}},
        "fv_margin_nominal": 1.0, "fv_margin_optimised": 0.84, "inside_band": True, "evaluations": 48,
        "search": {"method": "differential evolution", "population_per_factor": 3, "population": 12,
                   "generations": 3, "evaluations": 48},
        "notes": ["damper.topmount.stiffness = 1.37e+05 is 3.5 % of its range from its lower bound 1.33e+05",
                  "the chosen design uses only 16 % of the F–v tolerance (84 % of the margin unused)",
                  "a short search: 3 generation(s) after an initial population of 12 designs"],
        "pareto_front": [{"objective_dB": -2.57, "fv_deviation": 0.16}], "history": [],
        "optimised_parameter_set": "czop_wszolek-optimised", "parameter_hash": "0123456789abcdef",
        "damperlab_version": "0.1.0", "seed": 0})
    _busy_figure(folder / "pareto.png", 30)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("story")
    assert main(["simulate", "--set", "test.duration=1.0", "--out", str(root / "paper")]) == 0
    assert main(["simulate", "--set", "test.duration=1.0", "--set", "damper.topmount.stiffness=140000",
                 "--out", str(root / "soft")]) == 0
    for name in ("paper", "soft"):  # tracking responses as the demo writes them
        result = dl.SimulationResult.load(root / name / "result.nc")
        response = tracking_response(result, np.arange(1.0, 30.5, 1.0), nperseg=1024)
        _write(root / name / "tracking.json", {k: v.tolist() for k, v in response.items()})
    studies = root / "studies"
    studies.mkdir()
    _calibration(studies / "calibration")
    _sensitivity(studies / "sensitivity")
    _optimisation(studies / "optimize")
    return root


@pytest.fixture(scope="module")
def report(outputs):
    out = outputs / "report.html"
    VERDICTS.clear()
    build_report([outputs / "paper", outputs / "soft", outputs / "studies"], out, title="Story", verdicts=VERDICTS)
    return out


VERDICTS: list = []


def test_verdicts_are_returned_failures_first(report):
    statuses = [v.status for v in VERDICTS]
    assert statuses[0] == "fail" and statuses == sorted(statuses, key=["fail", "warn", "ok", "info"].index)
    assert [v.topic for v in VERDICTS if v.status == "fail"] == ["lack of fit"]


def _text(path: Path) -> str:
    return html.unescape(re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", re.sub(r'src="data:[^"]+"', "", path.read_text()))))


def test_summary_comes_first_with_the_verdicts(report):
    page = report.read_text()
    sections = re.findall(r'<section id="([^"]+)"', page)
    assert sections[0] == "sec-summary" and sections.index("sec-simulate") == 1
    summary = html.unescape(page[page.index('id="sec-summary"'):page.index('id="sec-simulate"')])
    text = _text(report)
    for phrase in ("lack of fit", "model discrepancy", "residual 3.1 times the noise level",  # calibration.json's verdict
                   "2 of 3 parameters identifiable", "actuator.leakage_area",
                   "servo_valve.discharge_coefficient and actuator.leakage_area are correlated (r = -0.93)",
                   "3.5 % of its range from its lower bound", "84 % of the margin unused",
                   "3 generation(s) after an initial population of 12 designs",
                   "2 of 33 runs failed", "tracking gain peaks"):
        assert phrase in summary, phrase
    badges = re.findall(r'<span class="badge">(\w+)</span>', summary)
    assert badges[0] == "FAIL" and badges.index("OK") > max(i for i, b in enumerate(badges) if b == "check")
    assert "50–500 Hz -2.57 dB (negative = less)" in text  # the one sign convention


def test_several_runs_share_one_section_with_overlays(report):
    assert report.read_text().count('id="sec-simulate"') == 1
    simulate = _text(report).split("Simulation The virtual rig")[1].split("Calibration Model parameters")[0]
    assert "Key numbers of the runs, side by side" in simulate
    assert "Rod acceleration PSD of" in simulate and "paper" in simulate and "soft" in simulate
    assert "Tracking of" in simulate  # both tracking responses in one figure


def test_named_tables_and_correlation_by_parameter_name(report):
    text = _text(report)
    numbers = [int(n) for n in re.findall(r"<caption>Table (\d+)\.", report.read_text())]
    assert numbers == sorted(numbers) and numbers[0] == 1 and len(set(numbers)) == len(numbers)
    assert re.search(r"Table \d+\. Parameter correlation at the estimate", text)
    assert "topmount.damping servo_valve.discharge_coefficient actuator.leakage_area" in text  # header by name
    assert re.search(r"Table \d+\. Design changes .*'czop_wszolek-optimised'", text)
    assert "population_per_factor 3" in text and "generations 3" in text


def test_every_folder_has_its_provenance(report, outputs):
    page = report.read_text()
    block = page[page.index('id="sec-provenance"'):page.index('id="sec-data"')]
    rows = re.findall(r"<tr>(.*?)</tr>", block, re.S)
    folders = [r for r in rows if "UTC" in r]
    assert len(folders) == 5  # two simulations, calibration, sensitivity, optimisation
    calibrated = dl.parameter_hash(dl.load_parameters(outputs / "studies" / "calibration" / "calibrated.toml"))
    assert any(calibrated in r and "calibrated.toml" in r for r in folders)  # hash of the TOML it wrote
    assert sum("not recorded" in r for r in folders) == 2  # calibration and sensitivity record no version
    assert "version or parameter hash not recorded by" in page


def test_size_is_bounded(report):
    size = report.stat().st_size
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', report.read_text())
    assert len(images) == 16  # 2 overlays + 2 time windows + 3 calibration + 8 sensitivity + 1 Pareto
    assert size < SIZE_LIMIT, size


MEASURE = """<script>
window.addEventListener('load', () => {
  const vw = document.documentElement.clientWidth;
  const sections = [...document.querySelectorAll('section')].map(s => [s.id, s.getBoundingClientRect().top]);
  const tables = [...document.querySelectorAll('table')];
  const r = {vw, scrollWidth: document.documentElement.scrollWidth, height: document.documentElement.scrollHeight,
             sections, tables: tables.length,
             overflowing: tables.filter(t => t.getBoundingClientRect().right > vw + 0.5).map(t => t.caption ? t.caption.textContent : '?'),
             images: document.images.length,
             broken: [...document.images].filter(i => !i.complete || i.naturalWidth === 0).map(i => i.alt)};
  const pre = document.createElement('pre'); pre.id = 'measure'; pre.textContent = JSON.stringify(r);
  document.body.appendChild(pre);
});
</script>"""


def measure_in_chromium(report: Path, tmp: Path, width: int = LAPTOP_WIDTH) -> dict:
    """Layout facts of the report in headless Chromium at ``width`` px (a measuring script is added
    to a copy; the report itself has no script)."""
    page = tmp / "measured.html"
    page.write_text(report.read_text().replace("</body>", MEASURE + "</body>"))
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync", "--hide-scrollbars",
             "--force-device-scale-factor=1", f"--user-data-dir={tmp / 'profile'}", f"--window-size={width},900",
             "--virtual-time-budget=10000", "--dump-dom", page.as_uri()]
    done = subprocess.run([str(CHROMIUM), *flags], capture_output=True, text=True, timeout=120)
    found = re.search(r'<pre id="measure">(.*?)</pre>', done.stdout, re.S)
    assert found, done.stderr[-2000:]
    return json.loads(found.group(1).replace("&amp;", "&").replace("&lt;", "<").replace("&gt;", ">"))


@pytest.mark.skipif(not CHROMIUM.exists(), reason="headless Chromium not installed at /usr/bin/chromium "
                                                  "(Debian package 'chromium')")
def test_layout_in_headless_chromium_at_laptop_width(report, tmp_path):
    m = measure_in_chromium(report, tmp_path)
    assert m["vw"] == LAPTOP_WIDTH
    tops = dict(m["sections"])
    assert min(tops, key=tops.get) == "sec-summary"  # the summary is what one sees first
    assert m["tables"] > 10 and m["overflowing"] == []  # no table wider than the window
    assert m["scrollWidth"] <= LAPTOP_WIDTH  # nor anything else
    assert m["images"] == 16 and m["broken"] == []  # every figure decoded and laid out
