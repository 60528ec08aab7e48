"""A run's event log: what one mission observed and did, appended as it flies.

Every run (synthetic, recorded or live) appends typed records to one log (``EventLog``); its
score, recording, sensing tally and study row are computed from that log alone, so a stored
log can be re-scored or recorded after the fact. The schema is ``runlog.schema``'s;
``docs/run-log.md`` documents it for readers outside Python.
"""
