"""The phone / Quest web front end: HTTPS page + WebSocket server, protocol, certificates."""
