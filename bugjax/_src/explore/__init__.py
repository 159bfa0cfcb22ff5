"""``bugjax explore``: a local web page from a sweep's table to the replay of any episode.

``query`` (DuckDB over the Parquet chunks), ``figures`` (Plotly), ``replay`` (a row re-run on
MuJoCo C), ``overview`` (sweep and findings tables), ``app`` (the Dash page), ``server`` (binding
and serving) and ``export`` (the overview as one self-contained HTML file).
"""
