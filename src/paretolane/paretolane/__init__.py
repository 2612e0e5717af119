"""paretolane."""
