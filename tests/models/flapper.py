"""The shipped struts' previous recoil design, for the tests of what pure oil does when it is pulled: no recoil
chamber, and a flapper on the main orifice that closes it on extension, leaving recoil holes of 5e-5 m²
(``orifice.recoil_area``) to throttle the return into the lower chamber, which the rebound then pulls."""

from __future__ import annotations

from pathlib import Path

from bondsim.models.params import DATA

#: [m^2] the recoil holes behind the flapper (the shipped files' value before their recoil chamber)
FLAPPER_RECOIL_AREA = 5.0e-5


def flapper_design(name: str, directory: Path) -> Path:
    """A TOML file in ``directory``: the shipped strut ``name`` without its [recoil] table, with the flapper."""
    text = (DATA / f"{name}.toml").read_text()
    start = text.index("\n[recoil]")
    end = text.index("\n[", start + 1)
    text = text[:start] + text[end:]
    text = text.replace("\n[orifice]\n", f"\n[orifice]\nrecoil_area = {FLAPPER_RECOIL_AREA!r}\n", 1)
    path = directory / f"{name}_flapper.toml"
    path.write_text(text)
    return path
