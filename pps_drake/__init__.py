"""pps_drake: a Drake-based, model-verified reimplementation of Juett and Kuipers' peripersonal-space agent."""

__version__ = "0.1.0"
