"""Every figure of the toolkit, in one place: drawing over plain dicts, arrays and bytes.

This package knows no claim and reads no registry: each function draws what it is given (a check's
dict from results.json, a notebook's rows, an experiment's curves). The claims attach their figure
functions (``Claim.figures``) from here, and the reports lay the figures out
(:func:`verify.reporting.plots.render_case`). A figure change lands in one of these modules:

* :mod:`verify.figures.render` -- formats, resolution, sizes, the Agg backend, figure bytes, writing;
* :mod:`verify.figures.lemmas` -- the lemma claims' figures and the Lemma 1 overlays;
* :mod:`verify.figures.lemma4` -- Lemma 4's sample-complexity and phase-diagram figures;
* :mod:`verify.figures.experiments` -- the figures of ``zeta-verify experiments``;
* :mod:`verify.figures.notebooks` -- the notebooks' figures.

It sits above the base modules (numbers, the store's atomic writes) and below the claims; see the
layers in :mod:`verify`.
"""

__all__: list[str] = []
