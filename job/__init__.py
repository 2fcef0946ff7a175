"""The main job: the bench program, the drive and the plant wired into one session.

It sits above the program (`networks`) and the emulator (`drive_sim`), and below the
panel (`hmi`), life tests (`life`) and the command line (`camdrum`).
"""
