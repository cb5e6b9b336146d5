"""What `analyze` writes: analysis.json, the figures and the summary table.

analysis.json holds one section per analysis that ran ("design", "margins", "monte_carlo",
"sensors", "profiles", "recovery"), the campaign's cost ("campaign") and the list of
figures ("figures"); non-finite numbers (a margin with no crossing) are written as null.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 110


def _finite(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, np.generic):
        return _finite(value.item())
    return value


def write_json(report: dict, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_finite(report), indent=1, allow_nan=False) + "\n")
    return path


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _array(values) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def margins_figure(section: dict, path: Path) -> Path:
    v = np.array(section["v"])
    fig, ax = plt.subplots(2, 2, figsize=(9.0, 6.0), sharex=True)
    ax[0, 0].plot(v, _array(section["gain_margin_lower_db"]), label="lower")
    ax[0, 0].plot(v, _array(section["gain_margin_upper_db"]), label="upper")
    ax[0, 0].set_ylabel("gain margin (dB)")
    ax[0, 0].legend()
    ax[0, 1].plot(v, _array(section["phase_margin_deg"]))
    ax[0, 1].set_ylabel("phase margin (deg)")
    ax[1, 0].plot(v, 1e3 * _array(section["delay_margin_s"]))
    ax[1, 0].set_ylabel("delay margin (ms)")
    ax[1, 1].plot(v, _array(section["disk_margin"]))
    ax[1, 1].set_ylabel(r"disk margin $\alpha$ (balanced)")
    for a in ax[1]:
        a.set_xlabel("v (m/s)")
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
    fig.suptitle(f"margins at the plant input, ZOH h = {section['h']} s")
    return _save(fig, path)


def monte_carlo_figure(section: dict, path: Path) -> Path:
    fig, ax = plt.subplots(1, 2, figsize=(9.0, 3.6))
    for entry in section["bounds"]:
        radius = np.array(entry["worst_radius"])
        label = f"±{100 * entry['bound']:g} %: {entry['unstable']} of {entry['draws']} unstable"
        ax[0].hist(radius, bins=40, alpha=0.6, label=label)
        bad = radius >= 1.0
        ax[1].plot(np.array(entry["worst_speed"])[bad], radius[bad], "o", ms=3, label=f"±{100 * entry['bound']:g} %")
    ax[0].axvline(1.0, color="k", lw=0.8)
    ax[0].set_xlabel("worst spectral radius over the speeds")
    ax[0].set_ylabel("draws")
    ax[0].legend(fontsize=7)
    ax[1].set_xlabel("v at the worst radius (m/s)")
    ax[1].set_ylabel("spectral radius (unstable draws)")
    ax[1].legend(fontsize=7)
    for a in ax:
        a.grid(True, alpha=0.3)
    return _save(fig, path)


def sensors_figure(section: dict, path: Path) -> Path:
    fig, ax = plt.subplots(1, 2, figsize=(9.0, 3.6))
    for kind, key in (("roll bias", "phi_bias_deg"), ("gyro bias", "gyro_bias_deg_s")):
        rows = [r for r in section["bias"] if r["sensor"][key] != 0.0]
        v = [r["v"] for r in rows]
        ax[0].plot(v, [r["steady_phi_deg"] for r in rows], "o-", label=f"{kind}: lean (FMUs)")
        ax[0].plot(v, [r["predicted_phi_deg"] for r in rows], "k+", ms=9)
        ax[1].plot(v, [r["steady_delta_deg"] for r in rows], "o-", label=f"{kind}: steer (FMUs)")
        ax[1].plot(v, [r["predicted_delta_deg"] for r in rows], "k+", ms=9)
    ax[0].set_ylabel("steady roll angle (deg)")
    ax[1].set_ylabel("steady steer angle (deg)")
    for a in ax:
        a.set_xlabel("v (m/s)")
        a.legend(fontsize=7)
        a.grid(True, alpha=0.3)
    fig.suptitle(f"0.5 deg roll bias, 0.5 deg/s gyro bias (+: the sampled loop's equilibrium)")
    return _save(fig, path)


def profiles_figure(section: dict, path: Path) -> Path:
    fig, ax = plt.subplots(1, 2, figsize=(9.0, 3.6))
    for a, scan, label in (
        (ax[0], section["triangle"], "rate (m/s²)"),
        (ax[1], section["switching"], "dwell (s)"),
    ):
        a.loglog(scan["values"], scan["monodromy_spectral_radius"], ".-")
        a.axhline(1.0, color="k", lw=0.8)
        a.set_xlabel(label)
        a.set_ylabel("monodromy spectral radius")
        a.grid(True, which="both", alpha=0.3)
    ax[0].axvline(section["rho"], color="g", lw=0.8, label=r"$\rho$")
    ax[0].legend()
    ax[0].set_title("triangle over the range")
    ax[1].set_title("switching between the ends")
    return _save(fig, path)


def recovery_figure(section: dict, path: Path) -> Path:
    fig, ax = plt.subplots(1, 2, figsize=(9.0, 3.6))
    for a, kind, label in ((ax[0], "slap", "largest slap (N.m)"), (ax[1], "roll", "largest initial roll (deg)")):
        rows = [r for r in section["results"] if r["kind"] == kind]
        a.plot([r["v"] for r in rows], [r["largest"] for r in rows], "o-")
        a.set_xlabel("v (m/s)")
        a.set_ylabel(label)
        a.grid(True, alpha=0.3)
    ax[0].set_title(f"slap of {section['slap_width_s']} s, T_max = {section['T_max']} N.m")
    ax[1].set_title("recovered: unsaturated and decaying at the end")
    return _save(fig, path)


def worst_cases_figure(report: dict, path: Path) -> Path:
    fig, ax = plt.subplots(1, 3, figsize=(13.5, 3.6))
    recovery = report.get("recovery")
    if recovery:
        for r in recovery["results"]:
            if r["v"] == min(x["v"] for x in recovery["results"]):
                unit = "N.m" if r["kind"] == "slap" else "deg"
                ax[0].plot(r["trace"]["time"], r["trace"]["phi_deg"], label=f"{r['kind']} {r['largest']:.1f} {unit}")
        ax[0].set_title(f"largest recovered at {min(x['v'] for x in recovery['results'])} m/s")
        ax[0].legend(fontsize=7)
    profiles = report.get("profiles")
    if profiles:
        for run in profiles["fmu_runs"]:
            kind, _, _, p = run["profile"]
            ax[1].semilogy(run["time"], np.abs(run["phi_deg"]) + 1e-12, label=f"{kind} {p:.3g}")
        ax[1].set_title("speed profiles through the FMUs, phi(0) = 0.5 deg")
        ax[1].legend(fontsize=7)
    for a in ax[:2]:
        a.set_xlabel("t (s)")
        a.set_ylabel("phi (deg)" if a is ax[0] else "|phi| (deg)")
    monte_carlo = report.get("monte_carlo")
    if monte_carlo:
        for e in monte_carlo["bounds"]:
            if e.get("worst_draw"):
                w = e["worst_draw"]
                ax[2].plot(w["v"], w["radius"], label=f"±{100 * e['bound']:g} %: draw {w['draw']}")
        ax[2].axhline(1.0, color="k", lw=0.8)
        ax[2].set_title("worst model-error draw: sampled loop")
        ax[2].set_xlabel("v (m/s)")
        ax[2].set_ylabel("spectral radius of Ad + Bd K")
        ax[2].legend(fontsize=7)
    for a in ax:
        a.grid(True, alpha=0.3)
    return _save(fig, path)


FIGURES = {
    "margins": margins_figure,
    "monte_carlo": monte_carlo_figure,
    "sensors": sensors_figure,
    "profiles": profiles_figure,
    "recovery": recovery_figure,
}


def figures(report: dict, out: Path) -> list[str]:
    written = []
    for name, draw in FIGURES.items():
        if name in report:
            written.append(draw(report[name], out / f"{name}.png").name)
    if "recovery" in report or "profiles" in report or "monte_carlo" in report:
        written.append(worst_cases_figure(report, out / "worst_cases.png").name)
    return written


def _fmt(value, spec: str) -> str:
    return "—" if value is None or (isinstance(value, float) and not math.isfinite(value)) else format(value, spec)


def summary(report: dict) -> str:
    """The summary table: one line per figure the README reports."""
    rows = []
    d = report["design"]
    rows.append(("design", f"{d['bicycle']} bicycle, v in [{d['v_range'][0]}, {d['v_range'][1]}] m/s, h = {d['h']} s, T_max = {d['T_max']} N.m"))
    if "margins" in report:
        m = report["margins"]
        s = m["summary"]
        rows.append(("smallest disk margin", f"{s['disk_margin_min']:.3f} at {s['disk_margin_min_v']:.4g} m/s ({len(m['v'])} speeds)"))
        rows.append(("gain margins (worst)", f"lower {_fmt(s['gain_margin_lower_db_max'], '.1f')} dB, upper {_fmt(s['gain_margin_upper_db_min'], '.1f')} dB"))
        rows.append(("phase / delay margin (worst)", f"{s['phase_margin_deg_min']:.1f} deg at {s['phase_margin_deg_min_v']:.4g} m/s / {1e3 * s['delay_margin_s_min']:.1f} ms at {s['delay_margin_s_min_v']:.4g} m/s"))
        a = s["at_v_min"]
        rows.append((f"at {a['v']} m/s", f"GM {_fmt(a['gain_margin_lower_db'], '.1f')} / +{_fmt(a['gain_margin_upper_db'], '.1f')} dB, PM {a['phase_margin_deg']:.1f} deg, delay {1e3 * a['delay_margin_s']:.1f} ms, disk {a['disk_margin']:.3f}"))
    if "monte_carlo" in report:
        for e in report["monte_carlo"]["bounds"]:
            rows.append((f"model error ±{100 * e['bound']:g} %", f"{e['unstable']} of {e['draws']} draws unstable ({100 * e['fraction']:.2f} %, 95 %: {100 * e['fraction_95'][0]:.2f}–{100 * e['fraction_95'][1]:.2f} %), worst radius {max(e['worst_radius'], default=0.0):.5f}"))
    if "sensors" in report:
        for r in report["sensors"]["bias"]:
            if r["v"] == 1.7 or r["v"] == report["sensors"]["bias"][0]["v"]:
                m = r["sensor"]
                what = f"roll bias {m['phi_bias_deg']} deg" if m["phi_bias_deg"] else f"gyro bias {m['gyro_bias_deg_s']} deg/s"
                if r["settled"]:
                    text = f"lean {r['steady_phi_deg']:+.3f} deg, steer {r['steady_delta_deg']:+.2f} deg (the loop's equilibrium)"
                else:
                    text = (
                        f"not settled after 20 s (phi {r['steady_phi_deg']:+.3g} deg); equilibrium lean {r['predicted_phi_deg']:+.3f} deg, "
                        f"steer {r['predicted_delta_deg']:+.2f} deg, T_delta {r['equilibrium_T_delta']:+.2f} N.m"
                    )
                rows.append((f"{what} at {r['v']} m/s", text))
        for r in report["sensors"]["noise"]:
            where = f"test {r['test']}" if r["test"] else f"v = {r['profile'][1]} m/s"
            rows.append((f"{'nominal' if r['sensor'] else 'exact'} sensors, {where}", f"rms phi {r['rms_phi_deg']:.4f} deg, max |phi| {r['max_abs_phi_deg']:.3f} deg, rms T_delta {r['rms_T_delta']:.3f} N.m, max {r['max_abs_T_delta']:.2f} N.m, saturated {r['saturated_s']:.2f} s"))
    if "profiles" in report:
        p = report["profiles"]
        for scan in (p["triangle"], p["switching"]):
            what = "triangle rates (m/s²)" if scan["kind"] == "triangle" else "switching dwells (s)"
            spans = ", ".join(f"{a:.3g}–{b:.3g}" for a, b in scan["unstable_intervals"]) or "none"
            rows.append((f"unstable {what}", spans))
    if "recovery" in report:
        r = report["recovery"]
        slaps = [x for x in r["results"] if x["kind"] == "slap"]
        rolls = [x for x in r["results"] if x["kind"] == "roll"]
        def at(x, spec):
            return ("≥ " if x["largest"] >= x["limit"] else "") + format(x["largest"], spec)

        rows.append((f"largest slap ({r['slap_width_s']} s)", ", ".join(f"{at(x, '.1f')} N.m at {x['v']:g}" for x in slaps)))
        rows.append(("largest initial roll", ", ".join(f"{at(x, '.2f')} deg at {x['v']:g}" for x in rolls)))
        rows.append(("  their peak roll (deg)", ", ".join(f"{x['peak_phi_deg']:.1f}/{y['peak_phi_deg']:.1f} at {x['v']:g}" for x, y in zip(slaps, rolls, strict=False))))
    for t in report.get("targets", []):
        verdict = "met" if t["met"] else "NOT met"
        rows.append((f"target: {t['target']}", f"{verdict} (measured {t['measured']})"))
    if "campaign" in report:
        c = report["campaign"]
        rows.append(("campaign", f"{c['workers']} workers, {c['seconds']:.1f} s, {c['fmu_runs']} FMU runs"))
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k:<{width}}  {v}" for k, v in rows)
