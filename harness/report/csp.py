"""The Content-Security-Policy of the pages: nothing remote, no inline script.

A submission report has no script at all; the class index loads only its own sort script from
its assets folder (``script-src 'self'``). Styles are inline (the pages work as single files
beside their pictures), pictures are the report's own files or data: URLs.
"""

from __future__ import annotations

CSP = (
    "default-src 'none'; img-src 'self' data:; style-src 'unsafe-inline'; "
    "script-src 'none'; base-uri 'none'; form-action 'none'"
)
INDEX_CSP = CSP.replace("script-src 'none'", "script-src 'self'")
