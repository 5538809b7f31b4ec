"""Every public name of the module is declared in its type stubs (python/cropdust.pyi)."""

import re
import types

import cropdust

from conftest import REPO


def test_every_public_name_is_in_the_stubs():
    stubs = (REPO / "python" / "cropdust.pyi").read_text()
    declared = set(re.findall(r"^(?:def|class) (\w+)", stubs, re.M))
    declared |= set(re.findall(r"^(\w+)\s*[:=]", stubs, re.M))
    public = [
        n
        for n in dir(cropdust)
        if not n.startswith("_") and not isinstance(getattr(cropdust, n), types.ModuleType)
    ]
    missing = [n for n in public if n not in declared]
    assert not missing, missing
    # Methods and properties of the classes too.
    for cls in [cropdust.Scenario, cropdust.Planner]:
        body = stubs.split(f"class {cls.__name__}:", 1)[1].split("\nclass ", 1)[0]
        body = body.split("\ndef ", 1)[0]
        names = set(re.findall(r"^    def (\w+)", body, re.M))
        public = [n for n in vars(cls) if not n.startswith("_")]
        assert not [n for n in public if n not in names], (cls, public, names)
