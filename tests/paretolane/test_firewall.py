"""The DDS firewall's rules (paretolane.graph.firewall): the domain's port block, only the listed
sources, bad input refused in one line; nft itself accepts them (check mode)."""

import subprocess
import sys

import pytest
from paretolane.graph.dds import DdsConfigError
from paretolane.graph.firewall import domain_ports, nft_ruleset


@pytest.mark.parametrize(("domain", "ports"), [(0, (7400, 7649)), (42, (17900, 18149)), (101, (32650, 32899))])
def test_a_domain_owns_its_block_of_250_ports(domain, ports):
    assert domain_ports(domain) == ports


def test_the_rules_open_the_domains_ports_to_loopback_this_host_and_its_peers_only():
    rules = nft_ruleset("10.0.0.1", ["10.0.0.2", "10.0.0.1"], 42)
    assert 'iif "lo" accept' in rules
    assert "udp dport 17900-18149 ip saddr { 10.0.0.1, 10.0.0.2 } accept" in rules
    assert "udp dport 17900-18149 counter drop" in rules
    check = subprocess.run(["sh", "-c", "command -v nft"], capture_output=True)
    if check.returncode == 0:  # nft parses them (check mode: nothing is loaded)
        done = subprocess.run(["nft", "-c", "-f", "-"], input=rules, capture_output=True, text=True, timeout=30)
        assert done.returncode == 0, done.stderr


@pytest.mark.parametrize(
    ("address", "peers", "domain", "message"),
    [("10.0.0.1", ["host-b"], 1, "'host-b' is not an IPv4 address"), ("10.0.0.1", [], 233, "out of range 0..232")],
)
def test_bad_addresses_and_domains_are_refused(address, peers, domain, message):
    with pytest.raises(DdsConfigError, match=message):
        nft_ruleset(address, peers, domain)


def test_the_command_prints_the_rules_or_one_line_why_not():
    command = [sys.executable, "-m", "paretolane.graph.firewall"]
    done = subprocess.run([*command, "10.0.0.1", "7", "10.0.0.2"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "udp dport 9150-9399" in done.stdout, done.stderr
    for argv, message in [(["10.0.0.1", "x"], "DOMAIN must be a ROS_DOMAIN_ID"), (["10.0.0.1", "7", "b"], "'b'")]:
        bad = subprocess.run([*command, *argv], capture_output=True, text=True, timeout=60)
        assert bad.returncode == 2 and message in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
