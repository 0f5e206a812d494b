"""Missions: MAVLink mission items (:mod:`.item`, :mod:`.model`), their reduction, safety
check and fence, and the files that hold them (:mod:`.formats`)."""
