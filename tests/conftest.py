import os

from hypothesis import HealthCheck, settings

# Keep the default run quick on a shared 2-core machine; `HYPOTHESIS_PROFILE=thorough` for more.
settings.register_profile(
    "default", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("thorough", max_examples=1000, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
