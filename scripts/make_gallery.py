"""Regenerate docs/gallery.md: run `twowheel-mj paper` and write its figures and a frame of each
video into docs/figures/gallery/.

    python scripts/make_gallery.py              # runs the paper job (about a minute)
    python scripts/make_gallery.py --from results   # from a paper job's output folder
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--from", dest="source", metavar="DIR",
                        help="a paper job's output folder (default: run the job)")  # fmt: skip
    args = parser.parse_args(argv)
    from twowheel_mj.paper.gallery import write_gallery

    try:
        if args.source:
            page = write_gallery(args.source, ROOT / "docs")
        else:
            from twowheel_mj.cli import main as cli

            with tempfile.TemporaryDirectory() as folder:
                out = Path(folder) / "results"
                status = cli(["paper", "--out", str(out)])
                if status:
                    return status
                page = write_gallery(out, ROOT / "docs")
    except ValueError as error:
        print(f"make_gallery: {error}", file=sys.stderr)
        return 2
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
