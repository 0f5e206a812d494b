"""The world a plan is made in: scenario, zones, zone files, schedules, geodesy, terrain."""
