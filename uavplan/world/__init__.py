"""The world a plan is made in: scenario, zones, geodesy, terrain."""
