"""A newcomer's run of the CLI over every robot ``extjac robots`` lists.

For each robot, only ``--robot NAME`` and (for a robot with several suggested tips) one ``--tip``
are given, as a new user would, and the chain info -> fit --path circle -> repeat -> animate is run,
each command as its own process under ``timeout 240``. Exit codes, wall times (s), the JSON results
and the first stderr line that explains a failure are kept per robot in ``DIR/raw/NAME.json`` (a
re-run reuses them unless ``--fresh``), and a Markdown table with a summary is written.

Usage (from the worktree root)::

    /work/main/.venv/bin/python scripts/newcomer_table.py [--out-dir DIR] [--only NAME ...] [--fresh]

This is a measurement script: it changes nothing in the library and asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
PYTHON = "/work/main/.venv/bin/python"
LIMIT_S = 240
DRIFT_OK = 1e-9  # rad: the fitted design returns to its start to rounding
RATIO_OK = 1.10  # fitted / pinv joint-velocity norm

# One sensible tip where the robot suggests several: an arm's end effector or gripper, a humanoid's
# right hand, a quadruped's front-left foot, a hand's index fingertip.
TIPS: dict[str, str] = {
    "a1": "FL_foot", "alex_nub_hands": "rightNub",
    "alex_psyonic_hands": "RightPsyonicAbilityBaseLink", "alex_sake_hands": "RightSakePalmLink",
    "alexander": "RIGHT_FOOT_IMU_LINK",  # lower body only: a foot
    "allegro_left_hand": "link_3.0_tip", "allegro_right_hand": "link_3.0_tip",
    "anymal": "LF_FOOT", "anymal_c": "LF_FOOT", "anymal_kinova": "j2s6s200_end_effector",
    "b1": "FL_foot", "b1_z1": "gripperMover", "baxter": "right_gripper_base_link",
    "bolt": "FL_FOOT", "centauro": "ball1_tip", "g1": "right_rubber_hand",
    "g1_with_hands": "right_hand_palm_link", "go1": "FL_foot", "go2": "FL_foot",
    "human": "right_hand", "hyq": "lf_foot", "icub": "r_hand_dh_frame",
    "icub_reduced": "r_hand_dh_frame", "laikago": "FL_foot", "pr2": "r_gripper_palm_link",
    "quadruped": "FL_contact", "romeo": "r_wrist", "simple_humanoid": "r_wrist",
    "simple_humanoid_classical": "r_wrist", "solo12": "FL_FOOT", "solo8": "FL_FOOT",
    "talos": "gripper_right_motor_double_link", "talos_box": "gripper_right_motor_double_link",
    "talos_full": "gripper_right_motor_double_link",
    "talos_full_box": "gripper_right_motor_double_link",
    "tiago": "hand_palm_link", "tiago_dual": "hand_right_palm_link",
    "tiago_no_hand": "wrist_ft_tool_link", "tiago_pro": "gripper_right_base_link",
}

# Informational stderr lines every command prints for a reduced or fixed-base model.
_ROUTINE = ("left out ", "fixed ")


def run(args: list[str]) -> dict[str, Any]:
    """Run ``python -m extjac ARGS`` under ``timeout``.

    Args:
        args: The CLI arguments after ``extjac``.

    Returns:
        ``cmd``, ``rc`` (124 on timeout), ``s`` (wall time, s), ``json`` (stdout parsed, or None),
        ``stderr`` (its lines) and ``why`` (the line explaining a non-zero exit, else None).
    """
    cmd = ["timeout", str(LIMIT_S), PYTHON, "-m", "extjac", *args]
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    secs = time.perf_counter() - t0
    try:
        out = json.loads(proc.stdout) if proc.stdout.strip() else None
    except json.JSONDecodeError:
        out = None
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    return {"cmd": " ".join(cmd[3:]), "rc": proc.returncode, "s": round(secs, 1), "json": out,
            "stderr": lines, "why": explain(proc.returncode, lines)}


def explain(rc: int, lines: list[str]) -> str | None:
    """The stderr line that explains a non-zero exit code (None for exit 0)."""
    if rc == 0:
        return None
    if rc == 124:
        return f"timed out after {LIMIT_S} s"
    if any(ln.startswith("Traceback") for ln in lines):
        return f"uncaught exception: {lines[-1].strip()}"
    for ln in lines:
        if "error" in ln.lower():
            return ln.strip()
    notes = [ln for ln in lines if notable(ln) is not None]
    return (notes or lines or [f"exit {rc}, no stderr"])[-1].strip()


def notable(line: str) -> str | None:
    """The line without its ``extjac CMD:`` prefix if it says more than the routine reduction."""
    body = line.split(": ", 1)[1] if line.startswith("extjac") and ": " in line else line
    return None if body.startswith(_ROUTINE) else line.strip()


def choose_chart(info: dict[str, Any]) -> tuple[list[str], int | None]:
    """The task options and redundancy a newcomer runs with, from ``info --json``.

    The default task when it is valid; else ``--chart position`` when that one is valid.

    Returns:
        The extra CLI options (``[]`` or ``["--chart", "position"]``) and the redundancy r of
        that task (None when neither task is valid).
    """
    if info.get("task_valid"):
        return [], info.get("redundancy")
    if info.get("redundancy_position") is not None:
        return ["--chart", "position"], info["redundancy_position"]
    return [], None


def robot_chain(name: str, tip: str | None, out_dir: Path) -> dict[str, Any]:
    """Run info, fit, repeat and animate for one robot as a newcomer would."""
    base = ["--robot", name] + (["--tip", tip] if tip else [])
    rec: dict[str, Any] = {"robot": name, "tip": tip, "info": run(["info", *base, "--json"])}
    info = rec["info"]["json"]
    if rec["info"]["rc"] != 0 or info is None:
        return rec
    task, r = choose_chart(info)
    rec["chart_opts"], rec["r"] = task, r
    design = out_dir / f"{name}.json"
    if r is not None and r >= 1:
        rec["fit"] = run(["fit", *base, *task, "--path", "circle", "--out", str(design), "--json"])
        if rec["fit"]["rc"] == 0:
            rec["repeat"] = run(["repeat", *base, *task, "--method", "pinv", str(design),
                                 "--cycles", "5", "--json"])
    rec["animate"] = run(["animate", *base, *task, "--out", str(out_dir / f"{name}.html"),
                          "--json"])
    return rec


def repeat_numbers(rep: dict[str, Any] | None) -> dict[str, Any]:
    """Statuses, the fitted design's largest drift (rad) and the velocity-norm ratio fitted/pinv."""
    res: dict[str, Any] = {"pinv": None, "fitted": None, "drift": None, "ratio": None}
    if not rep or not rep.get("json"):
        return res
    methods = rep["json"].get("methods", {})
    pinv = methods.get("pinv")
    fitted = next((v for k, v in methods.items() if k != "pinv"), None)
    if pinv:
        res["pinv"] = pinv.get("status")
    if fitted:
        res["fitted"] = fitted.get("status")
        if fitted.get("drift"):
            res["drift"] = max(fitted["drift"])
    if pinv and fitted and pinv.get("velocity_norm") and fitted.get("velocity_norm") is not None:
        res["ratio"] = fitted["velocity_norm"] / pinv["velocity_norm"]
    return res


def strip_prefix(line: str) -> str:
    """A stderr line without its ``extjac CMD:`` or ``extjac: error:`` prefix."""
    return re.sub(r"^extjac( [a-z]+)?: (error: )?", "", line.strip())


def row_notes(rec: dict[str, Any]) -> str:
    """The note cell: each step's failure line and repeat's remarks, each message once."""
    notes: dict[str, str] = {}
    info = rec["info"].get("json") or {}
    if rec["info"]["rc"] == 0 and rec.get("r") is None:
        notes[str(info.get("task_error"))] = "info"
    elif rec["info"]["rc"] == 0 and rec.get("r") == 0:
        notes["r = 0: nothing to fit"] = "info"
    for step in ("info", "fit", "repeat", "animate"):
        if rec.get(step) and rec[step]["why"]:
            notes.setdefault(strip_prefix(rec[step]["why"]), step)
        if step == "repeat" and rec.get(step):
            for ln in rec[step]["stderr"]:
                if notable(ln) and "error" not in ln:
                    notes.setdefault(strip_prefix(ln), step)
    return "; ".join(f"{step}: {msg}" for msg, step in notes.items())


def row_values(rec: dict[str, Any], base: str) -> dict[str, Any]:
    """One table row's values from a robot's record."""
    info = rec["info"].get("json") or {}
    fit, rep, ani = rec.get("fit"), rec.get("repeat"), rec.get("animate")
    nums = repeat_numbers(rep)
    return {
        "robot": rec["robot"], "base": base,
        "tip": rec["tip"] or (f"({info['frame']})" if info.get("frame") else "-"),
        "n": info.get("dof"), "m": info.get("task_dim"), "r": rec.get("r"),
        "chart": "position" if rec.get("chart_opts") else info.get("chart"),
        "fit": fit["rc"] if fit else None, "fit_s": fit["s"] if fit else None,
        "rep": rep["rc"] if rep else None, "pinv": nums["pinv"], "fitted": nums["fitted"],
        "drift": nums["drift"], "ratio": nums["ratio"],
        "ani": ani["rc"] if ani else None, "ani_s": ani["s"] if ani else None,
        "note": row_notes(rec), "ok": chain_ok(rec, nums),
    }


def chain_ok(rec: dict[str, Any], nums: dict[str, Any]) -> bool:
    """Whether the whole chain completed: fit 0, repeat 0 (drift, ratio in bounds), animate 0."""
    steps = [rec.get(s) for s in ("info", "fit", "repeat", "animate")]
    if any(s is None or s["rc"] != 0 for s in steps):
        return False
    return (nums["drift"] is not None and nums["drift"] <= DRIFT_OK
            and nums["ratio"] is not None and nums["ratio"] <= RATIO_OK)


def fmt(v: Any) -> str:
    """A table cell."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.2e}" if (v != 0 and (abs(v) < 1e-2 or abs(v) >= 1e4)) else f"{v:.3g}"
    return str(v).replace("|", "\\|")


COLUMNS = [("robot", "robot"), ("base", "base"), ("tip", "tip"), ("n", "n"), ("m", "m"),
           ("r", "r"), ("chart", "chart"), ("fit", "fit exit"), ("fit_s", "fit s"),
           ("rep", "repeat exit"), ("pinv", "pinv status"), ("fitted", "fitted status"),
           ("drift", "fitted max drift (rad)"), ("ratio", "velocity ratio"),
           ("ani", "animate exit"), ("ani_s", "animate s"), ("note", "note")]


def failure_groups(recs: list[dict[str, Any]]) -> dict[str, tuple[str, list[str]]]:
    """Robots grouped by the cause of their first failure (or unmet bound).

    Returns:
        For each cause (the message up to its first ';', with the robot's name and the numbers
        blanked), the exact message of its first robot and the robots.
    """
    groups: dict[str, tuple[str, list[str]]] = {}
    for rec in recs:
        why = first_failure(rec)
        if why:
            # the cause is what comes before the hint after ';' (lists of frames differ per robot)
            key = re.sub(r"[0-9][0-9.e+-]*", "#", why.replace(rec["robot"], "ROBOT").split(";")[0])
            groups.setdefault(key, (why, []))[1].append(rec["robot"])
    return groups


def first_failure(rec: dict[str, Any]) -> str | None:
    """The first step of the chain that did not complete, with its message (None if all did)."""
    info = rec["info"]
    if info["rc"] != 0:
        return f"info exit {info['rc']}: {info['why']}"
    if rec.get("r") is None:
        return f"no valid task (full or position): {info['json'].get('task_error')}"
    for step in ("fit", "repeat", "animate"):
        if rec.get(step) and rec[step]["rc"] != 0:
            return f"{step} exit {rec[step]['rc']}: {rec[step]['why']}"
    if rec.get("r") == 0:
        return "r = 0 for the task run (no redundancy: nothing to fit or repeat)"
    nums = repeat_numbers(rec.get("repeat"))
    if nums["fitted"] != "completed" or nums["pinv"] != "completed":
        return f"repeat statuses pinv={nums['pinv']}, fitted={nums['fitted']}"
    if nums["drift"] is None or nums["drift"] > DRIFT_OK:
        return f"fitted design's largest drift {nums['drift']} rad > {DRIFT_OK:g}"
    if nums["ratio"] is None or nums["ratio"] > RATIO_OK:
        return f"velocity-norm ratio fitted/pinv {nums['ratio']:.3g} > {RATIO_OK}"
    return None


def write_table(recs: list[dict[str, Any]], bases: dict[str, str], path: Path,
                listing_s: float) -> None:
    """Write the Markdown table and its summary."""
    rows = [row_values(rec, bases[rec["robot"]]) for rec in recs]
    lines = ["# A newcomer's run over every robot `extjac robots` lists", "",
             f"`scripts/newcomer_table.py`: {len(rows)} robots, each command under "
             f"`timeout {LIMIT_S}`, run one after another on a shared 2-core machine "
             f"(`robots --details --json` itself took {listing_s:.0f} s). Steps: `info --json`; "
             "if r >= 1, `fit --path circle`; if it fitted, `repeat --method pinv FILE.json "
             "--cycles 5`; always `animate` (its default methods). A tip in parentheses is the "
             "robot's default frame (no `--tip`). chart `position` means the full task has m > n "
             "and `--chart position` was used for every step.", "",
             "| " + " | ".join(h for _, h in COLUMNS) + " |",
             "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(fmt(row[k]) for k, _ in COLUMNS) + " |" for row in rows]
    ok = [row["robot"] for row in rows if row["ok"]]
    lines += ["", "## Summary", "",
              f"{len(ok)} of {len(rows)} robots complete the whole chain (info ok, fit 0, repeat 0 "
              f"with fitted drift <= {DRIFT_OK:g} rad and velocity ratio <= {RATIO_OK}, "
              f"animate 0): {', '.join(ok)}.", "",
              "Not completing, by first cause (the exact message of each group's first robot):", ""]
    groups = sorted(failure_groups(recs).values(), key=lambda g: -len(g[1]))
    for why, names in groups:
        lines.append(f"- **{len(names)}** ({', '.join(names)}): {why}")
    path.write_text("\n".join(lines) + "\n")


def main() -> None:
    """Run the chain over the listed robots and write the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-dir", type=Path, default=Path("/tmp/newcomer_table"))
    ap.add_argument("--table", type=Path, default=ROOT / "newcomer_table.md")
    ap.add_argument("--only", nargs="+", default=None)
    ap.add_argument("--fresh", action="store_true", help="ignore the kept raw records")
    opts = ap.parse_args()
    raw = opts.out_dir / "raw"
    raw.mkdir(parents=True, exist_ok=True)
    listing = run(["robots", "--details", "--json"])
    robots = listing["json"]["robots"]
    bases = {rb["name"]: rb["base"] for rb in robots}
    recs = []
    for rb in robots:
        name, keep = rb["name"], raw / f"{rb['name']}.json"
        if opts.only and name not in opts.only:
            if keep.exists():
                recs.append(json.loads(keep.read_text()))
            continue
        if keep.exists() and not opts.fresh:
            recs.append(json.loads(keep.read_text()))
            continue
        tips = rb.get("tip_frames") or []
        tip = TIPS.get(name, tips[0]) if len(tips) > 1 else None
        rec = robot_chain(name, tip, opts.out_dir)
        keep.write_text(json.dumps(rec, indent=1))
        recs.append(rec)
        print(name, first_failure(rec) or "ok", file=sys.stderr, flush=True)
    write_table(recs, bases, opts.table, listing["s"])


if __name__ == "__main__":
    main()
