"""Test configuration: hypothesis profiles.

``ci`` (the default under ``CI=true``) is derandomised with no example database, so a CI run
cannot flake; ``dev`` is hypothesis' default; ``thorough`` draws many more examples. Choose one
with ``ZETA_HYPOTHESIS_PROFILE``.
"""

import os

from hypothesis import HealthCheck, settings

settings.register_profile("ci", derandomize=True, database=None, deadline=None, max_examples=60,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", deadline=None, max_examples=100)
settings.register_profile("thorough", deadline=None, max_examples=2000,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("ZETA_HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))
