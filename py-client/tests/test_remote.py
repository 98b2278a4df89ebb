"""An external ``sim-server`` process: the env over a real socket with a token,
the same worlds as the embedded server, and a wrong token refused."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from binding_affordances import errors

from .conftest import TOKEN

ACTIONS = (8, 13, 10, 2, 12)


def run(env, seed):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in ACTIONS:
        obs, r, *_ = env.step(a)
        out.append(obs)
        rewards.append(r)
    return out, rewards


def test_external_server_gives_the_embedded_servers_worlds(external_server):
    remote = gymnasium.make(
        "BindingAffordances-v0", object="stick", address=external_server, token=TOKEN
    )
    local = gymnasium.make("BindingAffordances-v0", object="stick")
    assert remote.unwrapped._client.address == external_server
    assert local.unwrapped._client.embedded
    r_obs, r_rewards = run(remote, 21)
    l_obs, l_rewards = run(local, 21)
    remote.close()
    local.close()
    assert r_rewards == l_rewards and r_rewards[2] == 1.0
    for a, b in zip(r_obs, l_obs):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("token", [None, "wrong"])
def test_a_missing_or_wrong_token_is_refused(external_server, token):
    with pytest.raises(errors.AuthenticationError, match="token"):
        gymnasium.make("BindingAffordances-v0", address=external_server, token=token)


class LossyProxy:
    """A TCP proxy in front of ``target`` that, when armed, cuts the connection
    on which the server next answers before the client sees a byte of it: the
    server has done the work, the client lost the answer."""

    def __init__(self, target):
        import socket
        import threading

        self.target = target
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.url = "http://127.0.0.1:%d" % self.listener.getsockname()[1]
        self.armed = threading.Event()
        self.cuts = 0
        self.connections = 0
        self._threads = threading
        threading.Thread(target=self._accept, daemon=True).start()

    def lose_next_response(self):
        self.armed.set()

    def _accept(self):
        import socket

        while True:
            try:
                client, _ = self.listener.accept()
            except OSError:
                return
            server = socket.create_connection(self.target)
            self.connections += 1
            for s in (client, server):
                s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._threads.Thread(target=self._pipe, args=(client, server, False), daemon=True).start()
            self._threads.Thread(target=self._pipe, args=(server, client, True), daemon=True).start()

    def _pipe(self, src, dst, answers):
        try:
            while True:
                data = src.recv(65536)
                if not data:
                    break
                if answers and self.armed.is_set():
                    self.armed.clear()
                    self.cuts += 1
                    break
                dst.sendall(data)
        except OSError:
            pass
        # shutdown() wakes the other direction's blocked recv and sends the
        # client its FIN; close() alone would leave it waiting.
        for s in (src, dst):
            try:
                s.shutdown(__import__("socket").SHUT_RDWR)
            except OSError:
                pass
            s.close()

    def close(self):
        self.listener.close()


def test_a_lost_response_is_retried_without_running_anything_twice(external_server):
    port = int(external_server.rsplit(":", 1)[1])
    proxy = LossyProxy(("127.0.0.1", port))
    try:
        cut = gymnasium.make("BindingAffordances-v0", object="stick", address=proxy.url, token=TOKEN)
        twin = gymnasium.make("BindingAffordances-v0", object="stick", address=external_server, token=TOKEN)
        for env in (cut, twin):
            env.reset(seed=5)
        for i, a in enumerate(ACTIONS):
            if i == 1:
                proxy.lose_next_response()
            o_cut, r_cut, *_, i_cut = cut.step(a)
            o_twin, r_twin, *_, i_twin = twin.step(a)
            assert i_cut["sim_time"] == i_twin["sim_time"], i
            assert np.array_equal(o_cut, o_twin) and r_cut == r_twin
        # A Reset whose answer is lost places the object once.
        proxy.lose_next_response()
        o_cut, _ = cut.reset()
        o_twin, _ = twin.reset()
        assert np.array_equal(o_cut, o_twin)
        o_cut, *_ = cut.step(8)
        o_twin, *_ = twin.step(8)
        assert np.array_equal(o_cut, o_twin)
        assert proxy.cuts == 2 and proxy.connections >= 3
        cut.close()
        twin.close()
    finally:
        proxy.close()
