"""Documents made of numbers and figures: the paper's reproduction (:mod:`.reproduce`) and
the stability page (:mod:`.stability_report`)."""
