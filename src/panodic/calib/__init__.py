"""panodic.calib"""
