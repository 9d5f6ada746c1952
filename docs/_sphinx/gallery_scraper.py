"""A sphinx-gallery image scraper for figures that biasedmin writes to files.

``bm.viz`` saves its figures and videos to paths (and closes them), so the matplotlib scraper never sees
them. A gallery example names its output folder ``out``; after each code block this scraper embeds the PNG
and GIF files that appeared there since the last block, in the order they were written.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from sphinx_gallery.scrapers import figure_rst

SUFFIXES = (".png", ".gif")


class WrittenFigures:
    """Callable scraper: new image files in the example's ``out`` folder become the block's figures."""

    def __init__(self) -> None:
        self._seen: set[tuple[str, int]] = set()

    def __repr__(self) -> str:  # a stable repr keeps Sphinx's environment cache valid between builds
        return "WrittenFigures()"

    def __call__(self, block: object, block_vars: dict, gallery_conf: dict) -> str:
        out = block_vars["example_globals"].get("out")
        if not isinstance(out, (str, Path)) or not Path(out).is_dir():
            return ""
        new = []
        for p in Path(out).iterdir():
            key = (str(p), p.stat().st_mtime_ns)
            if p.suffix.lower() in SUFFIXES and key not in self._seen:
                self._seen.add(key)
                new.append(p)
        new.sort(key=lambda p: (p.stat().st_mtime_ns, p.name))
        names = []
        for src, dest in zip(new, block_vars["image_path_iterator"], strict=False):
            target = Path(dest).with_suffix(src.suffix.lower())  # a GIF stays a GIF (animated in the page)
            shutil.copyfile(src, target)
            names.append(str(target))
        return figure_rst(names, gallery_conf["src_dir"]) if names else ""


written_figures = WrittenFigures()
