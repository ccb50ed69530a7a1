"""The ``qpctrl`` command line."""
