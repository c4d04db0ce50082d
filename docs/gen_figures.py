"""Put the committed figures of ``results/`` into the site at build time.

Run by ``mkdocs-gen-files`` (``mkdocs.yml``): every PNG under ``results/`` is copied to the
same path in the site (``results/slew/slew_time_vs_angle.png``, ...), so the pages show the
committed figures without a second copy of them in git.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def figures() -> list[Path]:
    """The committed PNGs under ``results/``, relative to the repository root."""
    return sorted(p.relative_to(ROOT) for p in (ROOT / "results").rglob("*.png"))


def main() -> None:
    import mkdocs_gen_files

    for path in figures():
        with mkdocs_gen_files.open(path.as_posix(), "wb") as f:
            f.write((ROOT / path).read_bytes())


if __name__ in {"__main__", "<run_path>"}:
    main()
