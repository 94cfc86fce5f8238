"""The shipped apartment sets: which generator writes each, from which seeds, into which folder.

Both generators' command lines and ``himos scenes generate`` write a set through
:func:`write_shipped_set`, so they cannot drift apart. (Before this module existed,
``himos scenes generate`` regenerated ``sim/apartments`` with the v1 generator and so
replaced the shipped v2 homes with v1 ones.)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from himos_skills.errors import HimosError
from himos_skills.paths import APARTMENTS_DIR
from himos_skills.sim.apartment import Apartment, Split, split_of_name

GENERATOR_FORMATS = (1, 2)  # the apartment file format each generator writes; 2 is the shipped default


@dataclass(frozen=True)
class ShippedGenerator:
    """One generator and the set it ships: ``seeds`` by home name, written into ``folder``."""

    format: int
    seeds: Mapping[str, int]
    folder: Path
    generate: Callable[[str, Split, int], Apartment]
    save: Callable[[Apartment, Path, int], Path]


def shipped_generator(file_format: int = 2) -> ShippedGenerator:
    """The generator of apartment format ``file_format``: 2 for the shipped homes, 1 for ``sim/apartments/v1``."""
    if file_format == 1:
        from himos_skills.sim import apartment_generator as v1

        return ShippedGenerator(1, v1.SHIPPED_SEEDS, APARTMENTS_DIR / "v1", v1.generate_apartment, v1.save_apartment)
    if file_format == 2:
        from himos_skills.sim import apartment_generator_v2 as v2

        return ShippedGenerator(2, v2.SHIPPED_SEEDS, APARTMENTS_DIR, v2.generate_apartment, v2.save_apartment)
    raise HimosError(f"apartment format {file_format}: expected one of {', '.join(map(str, GENERATOR_FORMATS))}")


def describe(apartment: Apartment) -> str:
    """One line a generator prints per home written."""
    return (
        f"{len(apartment.rooms)} rooms, {apartment.floor_area:.1f} m2, "
        f"{len(apartment.interior_doors)} interior doors, {len(apartment.openings)} openings"
    )


def write_shipped_set(
    generator: ShippedGenerator,
    out: Path,
    only: Sequence[str] | None = None,
    plans: Path | None = None,
    echo: Callable[[str], None] = print,
) -> list[Path]:
    """Regenerate the homes of ``generator``'s set (those named in ``only``, else all) into ``out``.

    ``plans``, when given, also gets a PNG plan of each home. An unknown name in ``only`` is
    an error before anything is written, so a typo does not leave a half-written set.
    """
    unknown = sorted(set(only or ()) - set(generator.seeds))
    if unknown:
        raise HimosError(f"not a shipped home of the v{generator.format} set: {', '.join(unknown)}; expected some of {', '.join(generator.seeds)}")
    written = []
    for name, seed in generator.seeds.items():
        if only and name not in only:
            continue
        apartment = generator.generate(name, split_of_name(name), seed)
        path = generator.save(apartment, out / f"{name}.yaml", seed)
        echo(f"{path}: {describe(apartment)}")
        if plans is not None:
            from himos_skills.sim.plan_drawing import save_plan_png

            save_plan_png(apartment, plans / f"{name}.png", title=f"{name} (seed {seed})")
        written.append(path)
    return written


def main_for(file_format: int, description: str, argv: Sequence[str] | None = None) -> int:
    """The command line both generator modules run: ``--out``, ``--plans``, ``--only``."""
    import argparse

    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--out", type=Path, required=True, help="folder for the apartment files")
    parser.add_argument("--plans", type=Path, default=None, help="also draw each plan as a PNG into this folder")
    parser.add_argument("--only", nargs="*", default=None, help="names of the shipped homes to write (default: all)")
    args = parser.parse_args(argv)
    write_shipped_set(shipped_generator(file_format), args.out, args.only, args.plans)
    return 0
