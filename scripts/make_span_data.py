"""Extract the Span et al. (2000) nitrogen EOS coefficients from CoolProp.

Writes ``components/media/data/nitrogen_span2000.json``, which
:class:`bondsim.components.media.SpanNitrogen` reads at runtime, so CoolProp
is needed only to (re)generate the data file, never to run bondsim.

Usage::

    python scripts/make_span_data.py
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import CoolProp
import CoolProp.CoolProp as CP

OUT = Path(__file__).resolve().parent.parent / "components" / "media" / "data" / "nitrogen_span2000.json"

PROVENANCE = (
    "Span, R., Lemmon, E. W., Jacobsen, R. T., Wagner, W., Yokozeki, A. (2000). "
    "A Reference Equation of State for the Thermodynamic Properties of Nitrogen "
    "for Temperatures from 63.151 to 1000 K and Pressures to 2200 MPa. "
    "J. Phys. Chem. Ref. Data 29(6), 1361-1433."
)

# Term types components/media/reduced.py implements (sympy expression and numeric derivatives).
KNOWN_RESIDUAL = {"ResidualHelmholtzPower", "ResidualHelmholtzGaussian"}
KNOWN_IDEAL = {
    "IdealGasHelmholtzLead",
    "IdealGasHelmholtzLogTau",
    "IdealGasHelmholtzPower",
    "IdealGasHelmholtzPlanckEinsteinFunctionT",
}


def _dumps(data: dict) -> str:
    """JSON with one line per coefficient list, so diffs stay readable."""
    text = json.dumps(data, indent=1)
    return re.sub(r"\[[^\[\]{}]*\]", lambda m: " ".join(m.group(0).split()), text)


def main() -> None:
    fluid = json.loads(CP.get_fluid_param_string("Nitrogen", "JSON"))[0]
    eos = fluid["EOS"][0]
    for term in eos["alphar"]:
        if term["type"] not in KNOWN_RESIDUAL:
            raise SystemExit(f"unsupported residual term {term['type']}")
    for term in eos["alpha0"]:
        if term["type"] not in KNOWN_IDEAL:
            raise SystemExit(f"unsupported ideal-gas term {term['type']}")

    reducing = eos["STATES"]["reducing"]
    data = {
        "provenance": PROVENANCE,
        "generated_from": f"generated from CoolProp {CoolProp.__version__} "
        'get_fluid_param_string("Nitrogen", "JSON") -> EOS[0]',
        "bibtex_eos": eos["BibTeX_EOS"],
        "bibtex_cp0": eos["BibTeX_CP0"],
        "gas_constant": eos["gas_constant"],  # J/(mol K), the EOS's own value
        "molar_mass": eos["molar_mass"],  # kg/mol, the EOS's own value
        "reducing": {"T": reducing["T"], "rhomolar": reducing["rhomolar"]},  # K, mol/m^3
        "T_triple": eos["Ttriple"],
        "T_max": eos["T_max"],
        "p_max": eos["p_max"],
        "alphar": eos["alphar"],
        "alpha0": eos["alpha0"],
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(_dumps(data) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
