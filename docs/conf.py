"""Sphinx configuration: ``make docs`` builds docs/_build/html offline (no intersphinx, no CDN needed)."""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path[:0] = [str(ROOT / "src"), str(DOCS / "_sphinx")]
os.environ.setdefault("MPLBACKEND", "Agg")

from api_pages import write_pages  # noqa: E402

import biasedmin  # noqa: E402

write_pages(DOCS)  # the API reference from __all__, before autosummary reads it

project = "biasedmin"
author = "biasedmin contributors"
copyright = "the biasedmin contributors, MIT licence"
release = version = biasedmin.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
templates_path = ["_templates"]
exclude_patterns = ["_build", "_sphinx", "_templates", "auto_examples/*.ipynb", "auto_examples/*.py",
                    "sg_execution_times.rst"]
root_doc = "index"

# API reference: numpydoc renders the sections, autosummary writes one page per public name
autosummary_generate = True
autosummary_imported_members = True
autodoc_typehints = "none"  # numpydoc's Parameters already give the types; signatures stay readable
autodoc_default_options = {"member-order": "bysource"}
numpydoc_show_class_members = False  # the class template lists members itself (no stub-page warnings)
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# the executed gallery: examples/plot_*.py, each run once per build
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "within_subsection_order": "FileNameSortKey",
    "image_scrapers": ("matplotlib", "gallery_scraper.written_figures"),
    "remove_config_comments": True,
    "download_all_examples": False,
    "show_memory": False,
    "capture_repr": (),  # the examples print what they show; bm.viz's returned paths are not worth a line
    "min_reported_time": 1,
    "write_computation_times": False,
}

myst_heading_anchors = 3
suppress_warnings = ["myst.header"]

html_theme = "pydata_sphinx_theme"
html_title = f"biasedmin {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_static_path: list[str] = []
html_show_sourcelink = False

# a gallery example that starts a LocalCluster may leave a ResourceWarning behind; it is not the docs' concern
warnings.filterwarnings("ignore", category=ResourceWarning)
