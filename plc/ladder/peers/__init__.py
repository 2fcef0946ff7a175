"""One small program written for three soft-PLCs, to compare behaviour and speed (issue 15).

`program`: the program as ladder rungs for `plc.ladder`, its inputs scan by scan,
and what is compared; `pyrung_peer` and `awlsim_peer` the same program for pyrung
(ladder in Python) and awlsim (S7 AWL/STL); `bench`: ``camdrum bench peers``.
The peers are optional (``pip install '.[peers]'``).
"""
