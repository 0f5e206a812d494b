"""Flight logs and the judgement of flown tracks."""
