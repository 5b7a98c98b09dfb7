"""The validation report: Markdown helpers (:mod:`.markdown`), one module per section group
(``sections_*``) registered in one table (:mod:`.render`), the summary of claims
(:mod:`.claims`), the HTML page (:mod:`.html`) and its videos (:mod:`.media`)."""
