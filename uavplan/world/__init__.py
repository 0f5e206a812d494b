"""The world a plan is made in: zones, zone files, schedules, geodesy."""
