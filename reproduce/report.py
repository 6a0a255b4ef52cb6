"""``report.md`` of each experiment: the papers' numbers beside this project's."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import Any

from reproduce import mass, wind


def project_version() -> str:
    try:
        return version("viz-app")
    except PackageNotFoundError:  # pragma: no cover - run from a source tree
        return "unknown"


def _header(title: str, config: dict[str, Any], wall_s: float, computed: int,
            partial: tuple[int, int] | None) -> list[str]:
    size = "quick (fewer rounds and particles than the paper)" if config["quick"] else (
        "the paper's sizes")
    done = (f"{computed} rounds computed in {wall_s:.0f} s this run "
            f"(the others were read from `rounds/`)." if partial is None else
            f"**Partial report: {partial[0]} of {partial[1]} rounds**, the ones finished so "
            "far (`--report-only`); the same command without it computes the rest.")
    return [f"# {title}", "",
            f"viz-app {project_version()}; size: {size}; {done}", "",
            "Settings: " + ", ".join(f"`{k}` = {v}" for k, v in config.items()), "",
            "Each round's seed is derived from (experiment, model, round) alone "
            "(`reproduce.runner.round_seed`); every round's raw numbers are in "
            "`results.json`.", ""]


def wind_report(config: dict[str, Any], summary: dict[str, Any], figs: dict[str, str],
                wall_s: float, computed: int, partial: tuple[int, int] | None = None) -> str:
    lines = _header("In 't Veld et al., IV.B: wind-profile accuracy", config, wall_s, computed,
                    partial)
    lines += ["## RMS of the speed error (IV.B, Fig. 13b)", "",
              f"Reports of `{config['flight']}` taken as the truth, N(0, {wind.NOISE_MS} m/s) "
              "added to each wind component; one noise draw per round. *filtered*: the "
              "posterior of the report's second; *predicted*: the second before; *noise*: the "
              "noisy reports themselves.", "",
              "| filter settings | rounds | filtered RMS (m/s) | predicted RMS (m/s) | "
              "noise RMS (m/s) | paper |", "|---|---|---|---|---|---|"]
    for cfg, row in summary["noise"].items():
        f, p, n = row["filtered"], row["predicted"], row["noise"]
        lines.append(f"| {cfg} | {row['rounds']} | {f['rms_ms_mean']:.2f} ± "
                     f"{f['bootstrap_std_ms']:.2f} | {p['rms_ms_mean']:.2f} ± "
                     f"{p['bootstrap_std_ms']:.2f} | {n['rms_ms_mean']:.2f} | "
                     f"{wind.PAPER_RMS_MS} |")
    lines += ["", "± is the bootstrap spread over the reports (mean over rounds). *defaults*: "
              "the project's R_alt 25 (m/s)², α 0.5, Q 0.001; *true R*: R_alt = 1.5² = 2.25.",
              ""]
    first: dict[str, Any] = next(iter(summary["noise"].values()), {})
    if "filtered_vs_profile" in first:
        lines += ["Against the known profile beside the file (a simulated file):", "",
                  "| filter settings | filtered − profile RMS (m/s) | "
                  "true reports − profile RMS (m/s) |", "|---|---|---|"]
        for cfg, row in summary["noise"].items():
            lines.append(f"| {cfg} | {row['filtered_vs_profile']['rms_ms_mean']:.2f} | "
                         f"{row['reports_vs_profile']['rms_ms_mean']:.2f} |")
    lines += ["",
              "", "The paper's 0.67 m/s comes from AMDAR reports at Chicago O'Hare whose "
              "profile is smooth; here the 'truth' is every aircraft's own report, which "
              "differ between aircraft at the same altitude and second, so no profile can "
              "come closer to all of them than their spread.", ""]
    if summary["holdout"]:
        lines += [f"## Leave-aircraft-out ({summary['holdout_splits']} splits, "
                  f"{int(wind.HOLDOUT_SHARE * 100)} % of the aircraft held out)", "",
                  "| method | speed RMS (m/s) | direction RMS (deg) | vector RMS (m/s) |",
                  "|---|---|---|---|"]
        for m, r in summary["holdout"].items():
            lines.append(f"| {m} | {r['speed']:.2f} | {r['direction']:.1f} | "
                         f"{r['vector']:.2f} |")
        lines.append("")
    lines += ["## Figures", ""] + [f"![{k}]({v})" for k, v in figs.items()] + [""]
    return "\n".join(lines)


def _converged(row: dict[str, Any], none: str) -> str:
    """'converged/rounds (median s)', or ``none`` when no round converged."""
    if row["converged_after_s_median"] is None:
        return none
    return f"{row['converged']}/{row['rounds']} ({row['converged_after_s_median']:.0f})"


def mass_report(config: dict[str, Any], summary: dict[str, Any], figs: dict[str, str],
                wall_s: float, computed: int, partial: tuple[int, int] | None = None) -> str:
    lines = _header("Sun et al.: mass and thrust-setting experiments", config, wall_s, computed,
                    partial)
    lines += ["## V.A: simulated B737-700, 60,000 kg, η 0.96, true noise Σn2", "",
              "| assumed | rounds | mass (kg) | error | 2σ̄ m (kg) | η | 2σ̄ η | covered ±2σ | "
              "converged (median s) |", "|---|---|---|---|---|---|---|---|---|"]
    for m, r in summary["va"].items():
        conv = _converged(r, "-")
        lines.append(f"| {m} | {r['rounds']} | {r['mass_mean_kg']:,.0f} | "
                     f"{r['error_pct_mean']:+.1f} % | {r['two_sigma_m_kg']:,.0f} | "
                     f"{r['eta_mean']:.3f} | {r['two_sigma_eta']:.4f} | "
                     f"{r['covered_2sigma']}/{r['rounds']} | {conv} |")
    lines += ["", "The paper (Fig. 3): the assumed Σn1, below the true noise, traps the cloud "
              "in a local optimum; Σn2 converges to the truth; larger assumed noise widens "
              "the distributions.", "",
              "## V.C, Table V: uncertainty under each assumed model "
              "(simulated with Σn1/4²)", "",
              "| assumed | rounds | 2σ̄ m (kg) | % MTOW | paper (kg) | paper % | 2σ̄ η | "
              "paper 2σ̄ η | mass error |", "|---|---|---|---|---|---|---|---|---|"]
    for m, r in summary["table_v"].items():
        p = mass.PAPER_TABLE_V[m]
        lines.append(f"| {m} | {r['rounds']} | {r['two_sigma_m_kg']:,.0f} ± "
                     f"{r['two_sigma_m_se_kg']:,.0f} | "
                     f"{r['two_sigma_m_pct_mtow']:.2f} % | {p[0]:,.0f} | {p[1]:.2f} % | "
                     f"{r['two_sigma_eta']:.4f} | {p[2]:.4f} | {r['error_pct_mean']:+.2f} % |")
    lines += ["", "2σ̄: twice the mean over rounds of the final particle standard deviation "
              "(the paper's definition), ± its standard error over the rounds; "
              "% of MTOW with this project's MTOW "
              "(openap's 70,000 kg for the B737-700; the paper's % imply about 79,000 kg).", ""]
    if summary["real"]:
        lines += ["## VI: real flights with a recorded mass", "",
                  "| flight | rounds | truth (kg) | mean error | covered ±2σ | "
                  "converged (median s) |", "|---|---|---|---|---|---|"]
        for name, r in summary["real"].items():
            conv = _converged(r, "never")
            lines.append(f"| {name} | {r['rounds']} | {r['truth_mass_kg']:,.0f} | "
                         f"{r['error_pct_mean']:+.1f} % | {r['covered_2sigma']}/{r['rounds']} "
                         f"| {conv} |")
        if "real_all" in summary:
            a = summary["real_all"]
            lines += ["", f"Mean absolute error {a['mae_pct']:.1f} % and median "
                      f"{a['median_pct']:.1f} % over {a['runs']} runs, against the paper's "
                      f"{mass.PAPER_VI['mae_pct']} % and {mass.PAPER_VI['median_pct']} % over "
                      f"{mass.PAPER_VI['flights']} Citation II flights × "
                      f"{mass.PAPER_VI['rounds']} runs (whose data are not public).", ""]
    lines += ["## VII.A: m against η", "",
              "Fig. 9 (noise-free climbs) shows that η moves the trajectory far less than m; "
              "Fig. 11 shows the final cloud along the m–η ridge per assumed model.", "",
              "## Figures", ""] + [f"![{k}]({v})" for k, v in figs.items()] + [""]
    return "\n".join(lines)
