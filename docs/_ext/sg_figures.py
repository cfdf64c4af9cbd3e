"""A sphinx-gallery image scraper for the matplotlib Figures an example holds (named "sg_figures" in
docs/conf.py, a module so that Sphinx can cache the configuration)."""


def _figures(block, block_vars, gallery_conf):
    """The Figures in the example's globals not shown yet (the package's plots make Figures without
    pyplot, so sphinx-gallery's pyplot scraper does not see them)."""
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    seen = block_vars.setdefault("_chemomorph_seen", set())
    paths = []
    for obj in list(block_vars["example_globals"].values()):
        if isinstance(obj, Figure) and id(obj) not in seen:
            seen.add(id(obj))
            path = next(block_vars["image_path_iterator"])
            obj.savefig(path, dpi=90)
            paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])


def _get_sg_image_scraper():
    return _figures
