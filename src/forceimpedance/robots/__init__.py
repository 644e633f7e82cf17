"""Robots behind one protocol (:mod:`.protocol`): the controller's loop (:mod:`.loop`), its
safety layer (:mod:`.safety`) and the backends: the MuJoCo arm (:mod:`.mujoco`), Franka
through pylibfranka (:mod:`.franka`), Universal Robots through ur_rtde (:mod:`.ur`).

Nothing here is imported by ``import forceimpedance``; the real robots' packages are
imported only when their backend is built.
"""
