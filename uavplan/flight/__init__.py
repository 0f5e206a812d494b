"""Flight logs and their judgement against the scenario's zones."""
