"""The report's PNG figures (matplotlib, no display needed)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

DPI = 110


def _save(fig: Any, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path.name


def fig12(tr: dict[str, Any], path: Path) -> str:
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    t = np.array(tr["t_min"])
    ax[0].plot(t, tr["e"], ".", ms=3)
    ax[0].set_ylabel("innovation e (m/s)")
    ax[1].plot(t, tr["K"], ".", ms=3, color="tab:orange")
    ax[1].set_ylabel(f"gain K of the {tr['bin_ft']:.0f} ft bin")
    ax[2].semilogy(t, tr["P"], color="tab:green")
    ax[2].set_ylabel("P of the bin ((m/s)², log)")
    ax[2].set_xlabel("minutes since the first report")
    fig.suptitle(f"Fig. 12: the {tr['bin_ft']:.0f} ft bin as aircraft pass through it")
    return _save(fig, path)


def fig13(tr: dict[str, Any], summary: dict[str, Any], path: Path) -> str:
    fig, ax = plt.subplots(1, 2, figsize=(10, 5), gridspec_kw={"width_ratios": [2, 1]})
    h = np.array(tr["altitude_ft"])
    s, band = np.array(tr["speed_ms"]), np.array(tr["speed_2sigma_ms"])
    ax[0].fill_betweenx(h, s - band, s + band, alpha=0.25, label="±2σ")
    ax[0].plot(s, h, "-", label="estimate")
    ax[0].plot(tr["true_speed_ms"], tr["true_alt_ft"], "o", mfc="none", ms=4, label="true")
    ax[0].plot(tr["noisy_speed_ms"], tr["true_alt_ft"], "x", ms=4, label="noisy")
    ax[0].set_xlabel("wind speed (m/s)")
    ax[0].set_ylabel("altitude (ft)")
    ax[0].set_title(f"profile at {tr['profile_t_min']:.0f} min, reports of ±1 min")
    ax[0].legend(loc="best", fontsize=8)
    if tr["true_speed_ms"]:
        lo, hi = min(tr["noisy_speed_ms"]), max(tr["noisy_speed_ms"])
        ax[0].set_xlim(min(lo, s.min()) - 3, max(hi, s.max()) + 3)
    names, means, errs, colours = [], [], [], []
    shown = {"filtered": ("vs reports", "tab:blue"), "noise": ("noise", "tab:gray"),
             "filtered_vs_profile": ("vs profile", "tab:green")}
    for cfg, row in summary["noise"].items():
        for what, (label, colour) in shown.items():
            if what in row:
                names.append(f"{cfg}\n{label}")
                means.append(row[what]["rms_ms_mean"])
                errs.append(row[what]["bootstrap_std_ms"])
                colours.append(colour)
    ax[1].bar(range(len(names)), means, yerr=errs, capsize=4, color=colours)
    ax[1].axhline(0.67, color="k", ls="--", lw=1, label="paper 0.67 m/s")
    ax[1].set_xticks(range(len(names)), names, fontsize=7, rotation=30, ha="right")
    ax[1].set_ylabel("RMS of the speed error (m/s)")
    ax[1].legend(fontsize=8)
    fig.suptitle("Fig. 13: estimate against the true reports (IV.B)")
    return _save(fig, path)


def fig3(summary_rounds: dict[str, list[dict[str, Any]]], path: Path, truth: tuple[float, float]
         ) -> str:
    models = sorted(summary_rounds)
    fig, ax = plt.subplots(len(models), 2, figsize=(9, 2.2 * len(models)), squeeze=False)
    for r, model in enumerate(models):
        res = summary_rounds[model]
        oew, mtow = res[0]["oew_kg"], res[0]["mtow_kg"]
        mh = np.mean([x["mass_hist"] for x in res], axis=0)
        eh = np.mean([x["eta_hist"] for x in res], axis=0)
        me = np.linspace(oew, mtow, len(mh) + 1)
        ee = np.linspace(0.5, 1.1, len(eh) + 1)
        ax[r, 0].stairs(mh, me / 1000, fill=True, color="tab:red", alpha=0.7)
        ax[r, 0].axvline(truth[0] / 1000, color="k", lw=1)
        ax[r, 0].set_ylabel(f"assumed {model}")
        ax[r, 1].stairs(eh, ee, fill=True, color="tab:blue", alpha=0.7)
        ax[r, 1].axvline(truth[1], color="k", lw=1)
    ax[-1, 0].set_xlabel("mass (t)")
    ax[-1, 1].set_xlabel("thrust setting η")
    fig.suptitle("Fig. 3: final distributions of m and η (true noise Σn2)")
    return _save(fig, path)


def fig11(summary_rounds: dict[str, list[dict[str, Any]]], path: Path) -> str:
    models = sorted(summary_rounds)
    fig, ax = plt.subplots(1, len(models), figsize=(3 * len(models), 3.2), squeeze=False)
    for c, model in enumerate(models):
        res = summary_rounds[model]
        oew, mtow = res[0]["oew_kg"], res[0]["mtow_kg"]
        h = np.mean([x["mass_eta_hist"] for x in res], axis=0)
        ax[0, c].imshow(h.T, origin="lower", aspect="auto", cmap="viridis",
                        extent=(oew / 1000, mtow / 1000, 0.5, 1.1))
        ax[0, c].set_title(f"assumed {model}")
        ax[0, c].set_xlabel("mass (t)")
    ax[0, 0].set_ylabel("η")
    fig.suptitle("Fig. 11: η against m in the final cloud (VII.A)")
    return _save(fig, path)


def fig9(ridge: dict[str, Any], path: Path) -> str:
    fig, ax = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for col, (key, label) in enumerate((("by_eta", "η"), ("by_mass", "m (kg)"))):
        for name, tr in ridge[key].items():
            ax[0, col].plot(tr["t_s"], np.array(tr["distance_m"]) / 1000, label=f"{label} {name}")
            ax[1, col].plot(tr["t_s"], tr["tas_kt"])
        ax[0, col].legend(fontsize=7)
        ax[1, col].set_xlabel("time (s)")
    ax[0, 0].set_title(f"η varied, m = {ridge['mass_fixed_kg']:,.0f} kg")
    ax[0, 1].set_title(f"m varied, η = {ridge['eta_fixed']}")
    ax[0, 0].set_ylabel("distance flown (km)")
    ax[1, 0].set_ylabel("true airspeed (kt)")
    fig.suptitle("Fig. 9: varying η against varying m (noise-free)")
    return _save(fig, path)


def table_v(summary: dict[str, Any], paper: Mapping[str, tuple[float, ...]], path: Path) -> str:
    models = sorted(summary)
    x = np.arange(len(models))
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.5))
    ax[0].bar(x - 0.2, [summary[m]["two_sigma_m_kg"] for m in models], 0.4, label="this project")
    ax[0].bar(x + 0.2, [paper[m][0] for m in models], 0.4, label="paper")
    ax[0].set_ylabel("2σ̄ of m (kg)")
    ax[1].bar(x - 0.2, [summary[m]["two_sigma_eta"] for m in models], 0.4, label="this project")
    ax[1].bar(x + 0.2, [paper[m][2] for m in models], 0.4, label="paper")
    ax[1].set_ylabel("2σ̄ of η")
    for a in ax:
        a.set_xticks(x, models)
        a.set_ylim(0, a.get_ylim()[1] * 1.25)  # room for the legend above the bars
        a.legend(fontsize=8, ncols=2, loc="upper left")
    fig.suptitle("Table V: uncertainty under the assumed noise models")
    return _save(fig, path)


def real_errors(summary: dict[str, Any], paper_mae: float, path: Path) -> str:
    fig, ax = plt.subplots(figsize=(7, 3.5))
    names = sorted(summary)
    for i, name in enumerate(names):
        errs = summary[name].get("abs_error_pct", [])
        ax.plot(np.full(len(errs), i), errs, "o", alpha=0.6)
    ax.axhline(paper_mae, color="k", ls="--", lw=1, label=f"paper MAE {paper_mae} %")
    ax.set_xticks(range(len(names)), names, fontsize=8)
    ax.set_ylabel("|Δm| / m (%)")
    ax.legend(fontsize=8)
    fig.suptitle("VI: mass error on real flights with a recorded mass")
    return _save(fig, path)
