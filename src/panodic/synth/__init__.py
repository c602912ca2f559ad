"""panodic.synth"""
