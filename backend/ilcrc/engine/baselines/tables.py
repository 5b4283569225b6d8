"""The markdown tables `ilcrc reproduce --baselines` adds to trends.md: the baselines beside the paper's variants,
and the band-limited variants beside their full internal models."""

from __future__ import annotations

import json
from typing import Any

__all__ = ["band_limited_tables", "baseline_tables"]

_BASELINE_COLUMNS = (
    "family | learning | MSE 1 | MSE 10 | MSE 50 | MSE final | mean effort | ρ(I−GL) | ‖I−GL‖₂ "
    "| iterated map: ρ, ‖·‖₂ | converges | monotonic | design (s) | simulation (s)"
)
_BAND_LIMITED_COLUMNS = (
    "variant | internal model | states per channel | MSE 1 | MSE 10 | MSE 50 | MSE final | mean effort "
    "| trials to 1e-2 | slowest mode | ILC lifted ρ (errors) | design, cold (s)"
)


def _mse(row: dict[str, Any]) -> str:
    at = row["mse_at"]
    return " | ".join(f"{at[k]:.2e}" if k in at else "-" for k in ("1", "10", "50")) + f" | {row['final_mse']:.2e}"


def _table_head(name: str, columns: str) -> list[str]:
    """A condition's heading and the head of its markdown table; `columns` the header cells joined by " | "."""
    return [f"## {name} conditions", "", f"| {columns} |", "|" + "---|" * len(columns.split(" | "))]


def baseline_tables(summary: dict[str, Any]) -> list[str]:
    """Per condition: family, parameters, MSE at 1, 10, 50, last, mean effort, rho and 2-norm of I - GL (ILC) or
    Hara's norm (plug-in RC), the iterated map's verdict, and the timings."""
    lines = [f"# Classical baselines ({summary['trials']} trials, gantry, default parameters)", ""]
    for name, rows in summary["baselines"].items():
        lines += _table_head(name, _BASELINE_COLUMNS)
        for family, r in rows.items():
            c = r["condition"]
            if family == "plug-in-rc":
                rho, norm = "-", "-"
                iterated = f"{c['map']}: closed loop ρ {c['spectral_radius']:.6f}, ‖·‖∞ {c['norm']:.3f}"
            else:
                rho, norm = f"{c['spectral_radius']:.6f}", f"{c['norm']:.7g}"
                iterated = f"{c['map']}: {c.get('q_spectral_radius', c['spectral_radius']):.6f}, " + (
                    f"{c.get('q_norm', c['norm']):.3g}"
                )
            lines.append(
                f"| {family} | `{json.dumps(r['learning'])}` | {_mse(r)} | {r['mean_effort']:.3f} | {rho} | {norm} "
                f"| {iterated} | {c['converges']} | {c['monotonic']} | {r['timings']['design_s']:.3f} "
                f"| {r['timings']['simulate_s']:.3f} |"
            )
        lines.append("")
    return lines


def band_limited_tables(summary: dict[str, Any]) -> list[str]:
    """Per condition: each variant with its N-tap model and the band-limited ones (same weights): MSE at 1, 10,
    50, last, mean effort, trials to 1e-2 of trial 1, slowest mode, ILC's lifted error map radius, and the design
    time without remembered Riccati solutions."""
    lines = [f"# Band-limited internal models ({summary['trials']} trials, gantry, the variants' weights)", ""]
    for name, rows in summary["band_limited"].items():
        lines += _table_head(name, _BAND_LIMITED_COLUMNS)
        for r in rows.values():
            label = "N-tap" if r["harmonics"] is None else f"H = {r['harmonics']}"
            lifted, mode = r["lifted_error_radius"], r["slowest_mode"]
            lines.append(
                f"| {r['variant']} | {label} | {r['states_per_channel']} | {_mse(r)} | {r['mean_effort']:.3f} "
                f"| {r['trials_to_converge'] or '-'} | {mode['abs']:.7f} at {mode['frequency_hz']:.1f} Hz "
                f"| {'-' if lifted is None else f'{lifted:.7f}'} | {r['cold_design_s']:.3f} |"
            )
        lines.append("")
    return lines
