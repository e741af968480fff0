#!/usr/bin/env python3
"""patchboards/tools/derive-crossflow.py: derives
patchboards/er1193-fig16-crossflow.yaml, Figure 16 with a nonlinear normal
force, from patchboards/er1193-fig16.yaml.

    python3 patchboards/tools/derive-crossflow.py     # needs target/release/anacomp (or $ANACOMP)

The normal force of a slender body at small angle of attack, with the
viscous cross-flow term (Allen and Perkins, NACA Report 1048, 1951;
Jorgensen, NASA TR R-474, 1977):

    C_N = C_Na a + C_Naa a|a|,   C_Naa = eta C_dc A_p / A_ref,

enters every aerodynamic term of Figure 16 (the force of eq (1), the moment
of eq (2), the bending moment of eq (6) and the bending mode's forcing of
eq (7)) through a_N = a + k a|a|, k = C_Naa / C_Na. docs/nonlinear.md derives
k = 4.5 per rad (a declared assumption: eta = 0.65, C_dc = 1.2, A_p/A_ref = 14.0
for Saturn V's 110.6 m x 10.06 m, C_Na = 2.4 per rad from pot 5) and says
where the cross-flow's centre of pressure is put (with the linear load's).

On the machine: |a| is a function generator (a diode absolute-value
circuit, exact as a three-point table), a|a| a multiplier, k a_m a pot, and a
summer and an inverter give -a_N and +a_N to the pots that read a before
(each from the a_N of the sign it read a with). The a meter of the g4 loop (pot 58) still
reads a. Every other element, the impulse ICs and the run are Figure 16's.
"""

import os
import subprocess
import sys

import yaml


class Flow(list):
    """A list written on one line."""


class Block(str):
    """A string written as a literal block."""


yaml.add_representer(Flow, lambda d, v: d.represent_sequence("tag:yaml.org,2002:seq", v, flow_style=True))
yaml.add_representer(Block, lambda d, v: d.represent_scalar("tag:yaml.org,2002:str", v, style="|"))

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SRC = os.path.join(ROOT, "patchboards", "er1193-fig16.yaml")
DST = os.path.join(ROOT, "patchboards", "er1193-fig16-crossflow.yaml")

K = 4.5  # per rad: C_Naa / C_Na
ALPHA_M = 0.2  # rad, Figure 16's alpha_m
# The pots of the aerodynamic terms; each reads a_N of the sign it read a with
# (the readings differ in pot 43's: +a in the earlier one, -a in the default).
AERO = ["P5", "P10", "P31", "P43"]
SIGNED = {"alpha": "alphaN", "alpha_n": "alphaN_n"}


def main():
    with open(SRC, encoding="utf-8") as fh:
        fig16 = yaml.safe_load(fh)
    added = [
        {
            "id": "absA",
            "kind": "function",
            "input": "alpha",
            "table": Flow([Flow([-5, 5]), Flow([0, 0]), Flow([5, 5])]),
            "definition": "+|α|/α_m",
            "equation": "C_N = C_Nα α + C_Nαα α|α|",
            "note": "an absolute-value circuit: exact as three breakpoints; the table runs to ±5 MU (α = ±1 rad) so the large-σ studies are not cut off at α_m (beyond ±1 MU the real machine would overload)",
        },
        {
            "id": "Mcf",
            "kind": "multiplier",
            "inputs": [{"from": "alpha"}, {"from": "absA"}],
            "definition": "+α|α|/α_m²",
            "equation": "C_N = C_Nα α + C_Nαα α|α|",
            "note": "the cross-flow term's product",
        },
        {
            "id": "Pcf",
            "kind": "pot",
            "number": 60,
            "input": "Mcf",
            "setting": round(K * ALPHA_M, 12),
            "definition": "k α_m, k = C_Nαα/C_Nα",
            "equation": "C_N = C_Nα α + C_Nαα α|α|",
            "note": f"not in the report's table: k = {K:g} per rad (docs/nonlinear.md: η C_dc A_p/A_ref over C_Nα), α_m = {ALPHA_M:g} rad",
        },
        {
            "id": "alphaN_n",
            "kind": "summer",
            "inputs": [{"from": "alpha", "gain": 1}, {"from": "Pcf", "gain": 1}],
            "variable": "alpha",
            "max": ALPHA_M,
            "units": "rad",
            "definition": "−α_N/α_m, α_N = α + k α|α|",
            "equation": "C_N = C_Nα α + C_Nαα α|α|",
            "note": "the angle of attack the normal force sees: −(α + k α|α|)",
        },
        {
            "id": "alphaN",
            "kind": "inverter",
            "inputs": [{"from": "alphaN_n"}],
            "variable": "alpha",
            "max": ALPHA_M,
            "units": "rad",
            "definition": "+α_N/α_m",
            "equation": "C_N = C_Nα α + C_Nαα α|α|",
        },
    ]
    elements = []
    for e in fig16["elements"]:
        e = dict(e)
        if e["id"] in AERO:
            old = e["input"]
            if old not in SIGNED:
                sys.exit(f"{e['id']} reads {old}, not alpha or alpha_n: the cross-flow rewiring needs a look")
            e["input"] = SIGNED[old]
            e["note"] = (e.get("note", "") + "; " if e.get("note") else "") + f"cross-flow: reads {e['input']} (Figure 16: {old})"
        elements.append(e)
        if e["id"] == "alpha_n":
            elements.extend(added)
    out = {
        "title": "ER-1193 Figure 16 with nonlinear aerodynamics: C_N = C_Na a + C_Naa a|a| (cross-flow), Saturn V at t = 80 s",
        "source": "ER-1193 (Hayes International, 29 Nov 1965), Figure 16 (patchboards/er1193-fig16.yaml) and its Recommendation 3; the cross-flow coefficient is a declared assumption (docs/nonlinear.md)",
        "notes": Block(
            "Derived by patchboards/tools/derive-crossflow.py from er1193-fig16.yaml (rerun it when that\n"
            "patch changes). Added: absA (|a|), Mcf (a|a|), Pcf (k a_m, k = 4.5 per rad), alphaN_n and alphaN\n"
            "(-a_N, +a_N, a_N = a + k a|a|). Rewired to a_N: pots 5, 10, 31, 43, each to the sign of a it read.\n"
            "Everything else is Figure 16's, the 10 x impulse included, except that the impulse run's\n"
            "overloads (A1dd: the cross-flow term adds to the 10 x impulse's first instant) are rescaled\n"
            "by anacomp scale suggest --apply --only-overloads (amplitude scaling: the model is unchanged).\n"
            "Statistics: anacomp stats patchboards/er1193-fig16-crossflow.yaml --input I --output BM --output Yd\n"
            "  --t2 10 --intensity 3.141592653589793 --method statistical-linearization (or monte-carlo;\n"
            "  lyapunov needs --linearize, which drops the cross-flow term)\n"
        ),
        "machine": fig16["machine"],
        "elements": elements,
        "recorder": fig16["recorder"],
        "run": fig16["run"],
    }
    head = (
        "# patchboards/er1193-fig16-crossflow.yaml: ER-1193 Figure 16 with a nonlinear normal force\n"
        "# (cross-flow, C_N = C_Na a + C_Naa a|a|): generated by patchboards/tools/derive-crossflow.py\n"
        "# from er1193-fig16.yaml; do not edit by hand. docs/nonlinear.md says how and why.\n"
    )
    text = yaml.dump(out, sort_keys=False, allow_unicode=True, default_flow_style=None, width=150)
    with open(DST + ".tmp", "w", encoding="utf-8") as fh:
        fh.write(head + text)
    # The impulse run must not overload: rescale the amplifiers that do, with
    # the tool's own amplitude-scaling pass (it re-sets their pots and gains).
    anacomp = os.environ.get("ANACOMP", os.path.join(ROOT, "target", "release", "anacomp"))
    if not os.path.exists(anacomp):
        print(f"{anacomp} not found: build it (cargo build --release) or set ANACOMP", file=sys.stderr)
        os.remove(DST + ".tmp")
        return 1
    scaled = DST + ".scaled.tmp"
    subprocess.run(
        [anacomp, "scale", "suggest", DST + ".tmp", "--apply", "--only-overloads", "-o", scaled],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    with open(scaled, encoding="utf-8") as fh:
        text = fh.read()
    with open(DST + ".tmp", "w", encoding="utf-8") as fh:
        fh.write(head + text)
    os.remove(scaled)
    os.replace(DST + ".tmp", DST)
    print(f"wrote {DST}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
