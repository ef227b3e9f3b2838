"""Test configuration: the hypothesis profiles of the zeta-verify pytest plugin.

``ci`` (the default under ``CI=true``) is derandomised with no example database, so a CI run
cannot flake; ``dev`` is hypothesis' default; ``thorough`` draws many more examples. Choose one
with ``ZETA_HYPOTHESIS_PROFILE``. The profiles are defined once, in ``verify.pytest_plugin``.
"""

from verify.pytest_plugin import load_hypothesis_profile, register_hypothesis_profiles

register_hypothesis_profiles()
load_hypothesis_profile()
