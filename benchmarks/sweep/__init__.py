"""The end of a sweep: reading its jobs (:mod:`.jobs`), the Hydra callback that writes its
tables (:mod:`.aggregate`), figures (:mod:`.figures`), the warm launcher's warm-up
(:mod:`.warm`), the comparison of baselines (:mod:`.compare`), the robustness study
(:mod:`.robustness`), claims and statistics (:mod:`.claims`, :mod:`.stats`), the cross-plant
page (:mod:`.cross_plant`), the HTML report (:mod:`.report`, :mod:`.report_html`), the
results dataset and MLflow callbacks (:mod:`.results`, :mod:`.tracking`) and the sweep's exit
status (:mod:`.exit_status`).
"""
