"""Plants: what the controllers act on. Each plant has the same concepts under the same names:
``Surface`` (the environment), sensors, ``InnerLoop`` (the inner acceleration loop).

- :mod:`.onedof`: one task axis with an inner-loop transfer function ``Gaa(s)``;
- :mod:`.rcid`: the 6-dof Gough-Stewart mini-manipulator of the paper.
"""
