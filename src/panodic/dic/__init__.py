"""panodic.dic"""
