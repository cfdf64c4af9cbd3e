"""Sphinx configuration of the chemomorph documentation (``make docs`` builds it into docs/_build/html)."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "chemomorph"
author = "the chemomorph developers"
copyright = "2026, the chemomorph developers"  # noqa: A001  (the name Sphinx reads)

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx_gallery.gen_gallery",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_ext", "results/perf", "results/branches", "results/maps", "results/validation",
                    "results/*/*.md", "results/*/*/*.md"]
html_theme = "pydata_sphinx_theme"
html_title = "chemomorph"
html_theme_options = {"navigation_depth": 2, "show_toc_level": 2}
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_typehints = "description"
autosummary_generate = True
myst_heading_anchors = 3

# The dated result pages and the model notes link to run folders, CSV files and sources outside the
# site (they are read on GitHub too); those links are not documents, so their cross-reference warnings
# are not errors of the site.  Everything else stays a warning, and `make docs` turns warnings into errors.
suppress_warnings = ["myst.xref_missing", "myst.header", "image.not_readable", "misc.highlighting_failure"]
nitpicky = False


sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "image_scrapers": ("sg_figures", "matplotlib"),
    "download_all_examples": False,
    "within_subsection_order": "FileNameSortKey",
    "reset_modules": ("matplotlib",),
}
