"""Procedural indoor arena generator (McGuire et al. 2019, Appendix B) with MJCF/PNG/JSON/mesh writers."""
