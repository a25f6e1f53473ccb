"""The example files that ship with the package: experiments, campaigns, vehicles, scripts.

The top-level ``examples/`` folder of the source tree is installed as the package data of
``hla_mj.examples`` (as ``models/`` is ``hla_mj.models``), so an installed copy needs no
checkout: ``hla-mj examples`` lists them, ``hla-mj examples copy DIR`` copies them to edit,
and every command that takes an experiment, campaign or vehicle file also takes an installed
name (``hla-mj simulate fig8_open_loop``), looked up here.
"""
from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

from hla_mj.core.validation import ParameterError

__all__ = ["EXAMPLE_KINDS", "examples_dir", "list_examples", "example_path", "resolve_input",
           "copy_examples"]

#: Kind of input -> the examples' subfolder that holds it.
EXAMPLE_KINDS = {"experiment": "experiments", "campaign": "campaigns", "vehicle": "vehicles"}


def examples_dir() -> Path:
    """Folder of the shipped examples (installed as ``hla_mj.examples``; else the source tree's
    top-level ``examples/``)."""
    try:
        p = Path(str(resources.files("hla_mj.examples")))
        if (p / "experiments").is_dir():
            return p
    except ModuleNotFoundError:  # running from a source tree without install
        pass
    return Path(__file__).resolve().parents[2] / "examples"


def list_examples() -> dict[str, list[str]]:
    """Installed example names by kind (experiments, campaigns, vehicles; scripts: ``*.py``)."""
    d = examples_dir()
    out = {sub: sorted(p.stem for p in (d / sub).glob("*.toml")) for sub in EXAMPLE_KINDS.values()}
    out["scripts"] = sorted(p.name for p in d.glob("*.py") if p.name != "__init__.py")
    return out


def example_path(name: str, kind: str = "experiment") -> Path:
    """The installed example ``name`` (with or without ``.toml``) of ``kind``.

    Raises
    ------
    ParameterError
        Naming the installed examples of that kind when there is no such name.
    """
    sub = EXAMPLE_KINDS[kind]
    p = examples_dir() / sub / (name if name.endswith(".toml") else f"{name}.toml")
    if p.is_file():
        return p
    names = ", ".join(list_examples()[sub]) or "none"
    raise ParameterError(f"{kind} {name!r}: no such file, and no installed example of that name "
                         f"(installed {sub}: {names}; 'hla-mj examples copy DIR' copies them to edit)")


def resolve_input(arg: str | Path, kind: str = "experiment") -> Path:
    """A file argument: the path when it exists, else the installed example of that name.

    A plain name (``fig8_open_loop``) or a path into the source tree's ``examples/`` folder
    that does not exist from here (``examples/experiments/fig8_open_loop.toml`` run from
    another folder) both resolve to the installed copy.
    """
    p = Path(arg)
    if p.is_file():
        return p
    if p.exists():
        raise ParameterError(f"{kind} file {str(arg)!r} is a folder, expected a TOML file")
    parts = p.parts
    if len(parts) == 1 or (len(parts) == 3 and parts[0] == "examples" and parts[1] == EXAMPLE_KINDS[kind]):
        return example_path(p.name, kind)
    raise ParameterError(f"{kind} file {str(arg)!r} not found (installed examples: 'hla-mj examples')")


def copy_examples(dest: str | Path, overwrite: bool = False) -> list[Path]:
    """Copy every shipped example into ``dest`` (experiments/, campaigns/, vehicles/ and the
    scripts), keeping the relative paths between them, so the copies run and can be edited.

    Raises
    ------
    ParameterError
        When a file of that name is already in ``dest`` (unless ``overwrite``).
    """
    src, dst = examples_dir(), Path(dest)
    files = [p for p in sorted(src.rglob("*")) if p.is_file() and p.suffix in (".toml", ".py", ".md")
             and p.name != "__init__.py" and "__pycache__" not in p.parts and "out" not in p.relative_to(src).parts]
    clash = [str(p.relative_to(src)) for p in files if (dst / p.relative_to(src)).exists()]
    if clash and not overwrite:
        raise ParameterError(f"examples copy: {dst} already holds {len(clash)} of the example files "
                             f"({', '.join(clash[:3])}{', ...' if len(clash) > 3 else ''}); "
                             f"--overwrite replaces them")
    written = []
    for p in files:
        q = dst / p.relative_to(src)
        q.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(p, q)
        written.append(q)
    return written
