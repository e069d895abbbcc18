# A two-corridor set: the CC-SV corridor of the case study and a shorter, narrower second
# corridor with its own lane count and flush time (unset fields take corridor.*).
defaults:
  - cc_sv
  - _self_
corridors:
  - name: CC-SV
    a: CC
    b: SV
  - name: TV-SF
    a: TV
    b: SF
    lanes: 4
    tau: 1
