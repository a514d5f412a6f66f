"""The asyncio client of d2deltad, on grpc.aio: the calls of d2delta.Robot,
awaited, with the same arguments, units (mm, rad, s), results and errors.

    import asyncio
    import d2delta.aio

    async def main() -> None:
        async with d2delta.aio.connect() as robot:
            q = await robot.ik(10, -150)
            async with robot.lease("me"):
                await robot.enable()
                await robot.move_line(10, -150)
            async for state in robot.watch(0.1):  # endless: break out
                print(state.tool)
                break

    asyncio.run(main())
"""
from ._client import Robot, connect
from ._jog import Jog
from ._lease import Lease

__all__ = ["Jog", "Lease", "Robot", "connect"]
