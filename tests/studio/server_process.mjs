// Starts the real mamm-studio on a free loopback port (--port 0) and stops it with SIGTERM,
// checking that it exits cleanly. Reads the port and the API token from the address it prints
// (http://127.0.0.1:PORT/?token=TOKEN). Used by server.test.mjs, e2e.mjs, soak.mjs and
// http_latency.mjs.
import { spawn } from 'node:child_process';

// The value after `--name` on the command line, or `fallback`.
export function arg(name, fallback) {
  const i = process.argv.indexOf(name);
  return i > 0 && i + 1 < process.argv.length ? process.argv[i + 1] : fallback;
}

export async function startServer(bin, args = [], { timeoutMs = 20000 } = {}) {
  const proc = spawn(bin, ['--port', '0', ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
  let stdout = '', stderr = '';
  proc.stderr.on('data', (d) => { stderr += d; });
  let token = null;
  const port = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`mamm-studio did not start in ${timeoutMs} ms:\n${stderr}`)), timeoutMs);
    proc.stdout.on('data', (d) => {
      stdout += d;
      const m = /http:\/\/127\.0\.0\.1:(\d+)\/\?token=([A-Za-z0-9._~-]+) /.exec(stdout);
      if (m) { clearTimeout(timer); token = m[2]; resolve(Number(m[1])); }
    });
    proc.on('exit', (code) => { clearTimeout(timer); reject(new Error(`mamm-studio exited with ${code} before listening:\n${stderr}`)); });
  });
  const exited = new Promise((resolve) => proc.on('exit', (code, signal) => resolve({ code, signal })));
  return {
    port,
    token,
    base: `http://127.0.0.1:${port}`,
    // the page's address as printed (the studio sets the token cookie and redirects)
    pageUrl: (query = '') => `http://127.0.0.1:${port}/?token=${token}${query ? `&${query}` : ''}`,
    auth: { Authorization: `Bearer ${token}` },
    proc,
    get stderr() { return stderr; },
    // SIGTERM, then the exit status ({code, signal}); SIGKILL after 10 s.
    async stop() {
      proc.kill('SIGTERM');
      const timer = setTimeout(() => proc.kill('SIGKILL'), 10000);
      const r = await exited;
      clearTimeout(timer);
      return r;
    },
  };
}
