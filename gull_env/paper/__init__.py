"""The paper's analysis (Sec. 3.2): the sweep, `gull reproduce`, its figures, and the reference-flight generator."""
