"""Settings shared by every click command (``hazardval`` and ``hazardval reproduce``)."""

CONTEXT = {"show_default": True, "help_option_names": ["-h", "--help"], "max_content_width": 100}
