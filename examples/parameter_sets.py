"""The parameter sets of presets/: SSP 1.0 parameter files (.ssv), read with fmpy's read_ssv
(which validates them against the SSP 1.0 schema).

    start_values(path)  name -> value, typed as the file declares it (Real: float,
                        Integer: int, Boolean: bool), as simulate_fmu(start_values=...) takes them
    description(path)   the set's description attribute
    source(path)        where the set comes from (the file's preset annotation)
"""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PRESETS = ROOT / "presets"
# The annotation of each preset that names where its values come from.
SOURCE_ANNOTATION = "invalid.example.ieha-fmu.preset"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


def preset(name):
    """The file of the preset `name` (e.g. "fig_2_9")."""
    return PRESETS / f"{name}.ssv"


def typed(parameter):
    """The value of one of fmpy's ssd.Parameter (a string) in its declared type."""
    if parameter.type == "Real":
        return float(parameter.value)
    if parameter.type == "Integer":
        return int(parameter.value)
    if parameter.type == "Boolean":
        return parameter.value.strip() in ("true", "1")
    raise ValueError(f"{parameter.name}: an SSP {parameter.type} is no start value of these FMUs")


def start_values(path):
    from fmpy.ssp.ssd import read_ssv

    return {p.name: typed(p) for p in read_ssv(str(path)).parameters}


def _root(path):
    from lxml import etree

    return etree.parse(str(path)).getroot()


def description(path):
    return _root(path).get("description")


def source(path):
    for annotation in _root(path).iterfind(f"{{{SSV}}}Annotations/{{{SSC}}}Annotation"):
        if annotation.get("type") == SOURCE_ANNOTATION:
            return "".join(annotation.itertext()).strip()
    return None
