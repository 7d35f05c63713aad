"""The paper's analysis (Sec. 3.2): the sweep, `gull reproduce`, its figures, the reference-flight generator.

It reads flights and runs the core; it never imports the environments.
"""
