"""cocarry: human-humanoid collaborative carrying.

A Python implementation of the control framework of Agravante et al.,
"Human-Humanoid Collaborative Carrying", IEEE T-RO 2019 ("the paper"):
a force-aware walking MPC, a whole-body weighted QP and a carrying finite-state
machine, validated in MuJoCo with a simulated human partner.
"""

__version__ = "0.1.0"
