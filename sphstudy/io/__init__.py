"""Files from and for other tools: SPHINX deck import, VTU export (ParaView), atomic
writes."""
